"""The DC-motor benchmark's learning loop (benchmarks.dc_motor_loop: the learning node's task,
appendix C's protocol) on a small scale, against the node's own runner."""

from __future__ import annotations

import math

import numpy as np

from benchmarks import dc_motor as dc_motor_bench
from gpfrl_sim.plants.dc_motor import DCMotor, DCMotorParams
from tests.dc_motor_short import MAX_TRIALS, REFS, compiled_short_schedule


def test_the_benchmark_loop_takes_the_learning_node_s_steps() -> None:
    """The compiled loop of benchmarks/dc_motor.py and the node's own task and runner over the
    plant class, fed the same states, end with the same learner, trial for trial."""
    from gpfrl_core.runner import Runner
    from gpfrl_core.tasks import DCMotorObservation, DCMotorTracking

    # a stricter ITAE and short segments: failures, retries and reference changes in 0.3 s
    short = compiled_short_schedule()
    compiled, learner, settings, b = short.compiled, short.learner, short.settings, short.schedule
    used, trials_at, refs, plant = short.trials, short.trials_at, REFS, DCMotorParams()
    runner = Runner(DCMotorTracking(settings), learner, plant_resets=True)
    motor = DCMotor(plant)
    motor.reset()
    n_samples = round(b.segment / settings.period)
    t, i, k, trials = 0.0, 0, 0, 1
    while True:
        theta, omega, _ = motor.state
        step = runner.step(DCMotorObservation(t, theta, omega, math.radians(refs[i])))
        k += 1
        if step.command is None:  # a failure: the benchmark resets the plant, a new trial
            if trials >= MAX_TRIALS:
                break
            trials, k = trials + 1, 0
            motor.reset()
            continue
        if k == n_samples:
            i, k = i + 1, 0
            if i == refs.size:
                break
        motor.step(float(step.command[0]))
        t += settings.period
    assert used == trials > 1 and runner.trial == trials - 1  # it failed, then passed
    assert trials_at[-1] > 0
    assert learner.steps == compiled.steps > 1000
    np.testing.assert_array_equal(learner.w, compiled.w)
    np.testing.assert_array_equal(learner.v, compiled.v)


def test_learning_refines_the_prior_table_and_breaks_without_learning() -> None:
    bench = dc_motor_bench
    refs = np.array([90.0, -90.0, 90.0])
    plant = DCMotorParams()
    learned = bench.run_test("prior_strict", 0, refs, 15, plant)
    assert 1 < learned["trials_at"][0] <= 12  # the prior fails the stricter ITAE, then learns
    assert learned["trials_at"][-1] > 0  # and follows the inversions
    assert np.nanmax(learned["records"][1:, 4]) < 0.1  # steady-state error (deg)
    name, source, overrides, task_overrides = bench.VARIANTS["prior_strict"]
    frozen = {**overrides, "actor": {"alpha": 0.0}}
    bench.VARIANTS["_frozen"] = (name, source, frozen, task_overrides)
    try:
        stuck = bench.run_test("_frozen", 0, refs, 15, plant)
    finally:
        del bench.VARIANTS["_frozen"]
    assert stuck["trials_at"][0] == -1
