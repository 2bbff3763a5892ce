"""A small learning check on the cart-pole: GPFRL with the named changes learns to balance,
and the same learner with its actor frozen does not (fails when learning breaks); the default
(``refined``, the node's learner) learns within a few tens of trials."""

from __future__ import annotations

from benchmarks import cartpole as bench


def _runs(name: str, alpha: float, seeds: range) -> list[dict]:
    variant = bench.VARIANTS[name]  # learners/cartpole_<name>.yaml
    return [bench.run_one(variant, seed, 150, 10_000, alpha=alpha) for seed in seeds]


def _outcomes(alpha: float, seeds: range, name: str = "improved") -> list[str]:
    return [r["outcome"] for r in _runs(name, alpha, seeds)]


def test_improved_gpfrl_learns_to_balance_and_a_frozen_actor_does_not() -> None:
    seeds = range(2000, 2006)  # not the tuning seeds, not the evaluation seeds
    learned = _outcomes(100.0, seeds)
    assert learned.count("balanced") >= 5, learned  # 10,000 steps within 150 trials
    assert _outcomes(0.0, seeds).count("balanced") == 0


def test_the_default_learns_from_zero_weights_in_a_few_tens_of_trials() -> None:
    """The node's cart-pole learner (tasks/cartpole.yaml: learners/cartpole_refined.yaml) is
    the benchmark's default; from zero weights every run balances 10,000 steps within 30
    trials, and with its actor frozen none does."""
    from gpfrl_core.tasks import load_task_file, task_file_path

    assert bench.DEFAULT == "refined"
    tf = load_task_file(task_file_path("cartpole"))
    assert tf.learner.replace(seed=3) == bench.make_config(bench.VARIANTS[bench.DEFAULT], 3)
    assert not tf.learner.actor.prior and tf.learner.actor.init == 0.0  # nothing known a priori
    seeds = range(2000, 2006)  # not the tuning seeds, not the evaluation seeds
    learned = _runs(bench.DEFAULT, 100.0, seeds)
    assert all(r["outcome"] == "balanced" and r["trials"] <= 30 for r in learned), learned
    assert _outcomes(0.0, seeds, bench.DEFAULT).count("balanced") == 0


def test_printed_appendix_b_diverges_to_nan() -> None:
    """docs/gpfrl.md#infinite-actor-factor-and-nan-in-appendix-b"""
    result = bench.run_one(bench.VARIANTS["printed"], 0, 10, 10_000)
    assert result["outcome"] == "diverged (NaN)" and result["trials"] == 1
    guarded = bench.run_one(bench.VARIANTS["guarded"], 0, 50, 10_000)
    assert guarded["outcome"] == "failed"  # a finite guard: every trial fails


def test_the_benchmark_loop_takes_the_learning_node_s_steps() -> None:
    """The compiled loop of the cart-pole benchmarks and the node's own task and runner over
    the plant class (which resets itself after a failure, as cartpole_sim does) end with the
    same learner, trial for trial: one failure test (gpfrl_core.cartpole_limits) for both."""
    import numpy as np

    from benchmarks.cartpole_loop import run
    from gpfrl_core import GPFRL
    from gpfrl_core.runner import Runner
    from gpfrl_core.tasks import load_task_file, make_task, task_file_path
    from gpfrl_sim.plants.cartpole import CartPole, CartPoleParams

    tf = load_task_file(task_file_path("cartpole"))  # the node's: learners/cartpole_refined.yaml
    compiled, learner = GPFRL(tf.learner.replace(seed=7)), GPFRL(tf.learner.replace(seed=7))
    max_trials, max_steps = 15, 3000
    _, used, total = run(compiled.params, compiled.state, compiled.rng, CartPoleParams(),
                         max_trials, max_steps, True, np.zeros(max_trials + 1, dtype=np.int64),
                         np.zeros(3), np.zeros(4))  # fmt: skip
    runner = Runner(make_task(tf), learner, plant_resets=True)
    plant = CartPole()
    step = runner.step(plant.reset())
    trials, steps, plant_steps = 0, 0, 0
    while True:
        state, _ = plant.step(float(step.command[0]))
        steps, plant_steps = steps + 1, plant_steps + 1
        step = runner.step(state)
        if step.command is None:  # the failing state: the plant starts the next trial
            trials, steps = trials + 1, 0
            if trials >= max_trials:
                break
            step = runner.step(plant.reset())
        elif steps >= max_steps:
            trials += 1
            break
    assert used == trials > 1 and runner.trial == trials - (steps >= max_steps)
    assert plant_steps == total
    assert learner.steps == compiled.steps == total  # one learning step per plant step
    np.testing.assert_array_equal(learner.w, compiled.w)
    np.testing.assert_array_equal(learner.v, compiled.v)
