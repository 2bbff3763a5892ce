"""A learning check of GPFRL on the grid world of section 6.2.1 (appendix A), through the
benchmark's loop (benchmarks.gridworld_loop)."""

from __future__ import annotations

import numpy as np

from benchmarks import gridworld_loop as loop
from benchmarks.gridworld_plays import Play
from gpfrl_core import load_config
from gpfrl_core.config import shipped_learner
from gpfrl_core.learner import make_params, make_state
from gpfrl_sim.plants.gridworld import GridParams


def _play(
    config: str, random_starts: bool, plays: int, trials: int, fuzzy: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Mean steps per trial of the benchmark's GPFRL loop and the mean optimum."""
    cfg = load_config(shipped_learner(config))
    if fuzzy:
        cfg = loop.fuzzy_variant(cfg)
    params, g = make_params(cfg), GridParams()
    steps = np.zeros((plays, trials), dtype=np.int64)
    starts = np.zeros((plays, trials), dtype=np.int64)
    for p in range(plays):
        rng = np.random.Generator(np.random.PCG64([99, p, 0]))
        rng_env = np.random.Generator(np.random.PCG64([99, p, 1]))
        play = Play(random_starts, 5000, rng, rng_env, steps[p], starts[p])
        cut = loop.play(params, make_state(cfg), g, loop.ORDER_APPENDIX_A, True, True, play)
        assert cut == 0
    optimum = np.abs(starts // 10 - 4) + np.abs(starts % 10 - 5)
    return steps.mean(axis=0), optimum.mean(axis=0)


def test_gpfrl_as_configured_learns_the_fixed_start_path() -> None:
    """Appendix A's GPFRL (learners/gridworld_appendix_a.yaml): from about 45 steps in trial 1
    to the optimal 9 within 20 trials, averaged over 20 plays (seed 99)."""
    mean, optimum = _play("gridworld_appendix_a", False, 20, 20)
    assert mean[0] > 2.0 * optimum[0]
    assert mean[-5:].mean() <= 1.05 * 9.0


def test_gpfrl_fuzzy_variant_learns_random_starts_in_ten_trials() -> None:
    """The benchmark's gpfrl_fuzzy variant: within 5 % of the optimum over trials 10-12
    (40 plays, seed 99); appendix A's boxes are still about 2x the optimum there."""
    mean, optimum = _play("gridworld_appendix_a", True, 40, 12, fuzzy=True)
    assert mean[0] > 2.0 * optimum[0]
    assert mean[9:].sum() <= 1.05 * optimum[9:].sum()
