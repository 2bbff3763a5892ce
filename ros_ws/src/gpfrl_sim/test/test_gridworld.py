"""The grid world of section 6.2.1 and a learning check of GPFRL on it (appendix A)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from gpfrl_core import load_config
from gpfrl_core.config import shipped_config
from gpfrl_core.learner import make_params, make_state
from gpfrl_sim.plants import gridworld
from gpfrl_sim.plants.gridworld import EAST, NORTH, SOUTH, WEST, GridParams, GridWorld

BENCHMARKS = Path(__file__).resolve().parents[4] / "benchmarks"


def at(world: GridWorld, m: int, n: int) -> GridWorld:
    world.m, world.n = m, n
    return world


@pytest.mark.parametrize(
    ("cell", "action", "expected"),
    [
        ((1, 1), NORTH, (1, 1)),  # wall: stays
        ((1, 1), WEST, (1, 1)),  # wall: stays
        ((1, 1), EAST, (1, 2)),
        ((1, 1), SOUTH, (2, 1)),
        ((10, 10), SOUTH, (10, 10)),
        ((10, 10), EAST, (10, 10)),
        ((4, 4), NORTH, (3, 4)),
        ((4, 4), EAST, (4, 5)),
        ((4, 4), SOUTH, (5, 4)),
        ((4, 4), WEST, (4, 3)),
    ],
)
def test_moves_and_walls(cell: tuple[int, int], action: int, expected: tuple[int, int]) -> None:
    world = at(GridWorld(), *cell)
    (m, n), _, done = world.step(action)
    assert (m, n) == expected
    assert not done


@pytest.mark.parametrize(
    ("cell", "action", "code", "text"),
    [
        ((1, 1), NORTH, -1.0, -1.0),  # off the grid
        ((1, 1), EAST, 1.0, 1.0),  # towards the goal column
        ((1, 1), SOUTH, 1.0, 1.0),
        ((4, 6), SOUTH, 0.0, 1.0),  # onto the goal: appendix A's sign gives 0
        ((5, 5), EAST, 0.0, 1.0),
        ((4, 5), SOUTH, 0.0, 1.0),  # onto the goal row
        ((5, 5), NORTH, -1.0, -1.0),  # away from the goal row
        ((7, 8), WEST, 1.0, 1.0),
        ((7, 8), EAST, -1.0, -1.0),
    ],
)
def test_rewards(cell: tuple[int, int], action: int, code: float, text: float) -> None:
    for kind, expected in ((gridworld.REWARD_CODE, code), (gridworld.REWARD_TEXT, text)):
        world = at(GridWorld(GridParams(reward=kind)), *cell)
        assert world.step(action)[1] == expected


def test_goal_ends_the_episode_and_indexing() -> None:
    world = GridWorld()
    assert world.reset() == (1, 1)
    assert gridworld.state_index(5, 6, 10) == 45  # state 46 of eq. 6.2, 0-based
    for action in (EAST,) * 5 + (SOUTH,) * 3:
        assert not world.step(action)[2]
    assert world.step(SOUTH) == ((5, 6), 0.0, True)
    with pytest.raises(ValueError):
        world.step(4)


def test_random_starts_cover_every_cell_but_the_goal() -> None:
    world = GridWorld(seed=3)
    counts = np.zeros((10, 10), dtype=int)
    for _ in range(9900):
        m, n = world.reset(random=True)
        counts[m - 1, n - 1] += 1
    assert counts[4, 5] == 0
    others = np.delete(counts.ravel(), 45)
    assert others.min() > 50 and others.max() < 150  # 100 expected each


def test_windy_moves_randomly_about_20_percent() -> None:
    """With slip 0.2 a random direction replaces the chosen one: 15 % of moves go elsewhere
    (the random direction is the chosen one a quarter of the time)."""
    world = GridWorld(GridParams(slip=0.2), seed=11)
    n = 20_000
    other = np.zeros(4, dtype=int)
    for _ in range(n):
        (m, col), _, _ = at(world, 3, 3).step(EAST)
        if (m, col) != (3, 4):
            other[[(2, 3), (4, 3), (3, 2)].index((m, col)) + 1] += 1
    rate = other.sum() / n  # expected 0.15, sd 0.0025
    assert 0.14 < rate < 0.16
    assert all(abs(c / other.sum() - 1 / 3) < 0.03 for c in other[1:])
    assert GridWorld(GridParams(slip=0.0), seed=11).step(EAST)[0] == (1, 2)


def test_optimal_steps() -> None:
    assert np.array_equal(
        gridworld.expected_optimal_steps(GridParams()),
        [[abs(m - 5) + abs(n - 6) for n in range(1, 11)] for m in range(1, 11)],
    )
    windy = gridworld.expected_optimal_steps(GridParams(slip=0.2))
    assert 9.0 < windy[0, 0] < 12.0


def _play(
    config: str, random_starts: bool, plays: int, trials: int, fuzzy: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Mean steps per trial of the benchmark's GPFRL loop and the mean optimum."""
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import _gridworld_loop as loop
    finally:
        sys.path.remove(str(BENCHMARKS))
    cfg = load_config(shipped_config(config))
    if fuzzy:
        cfg = loop.fuzzy_variant(cfg)
    params, g = make_params(cfg), GridParams()
    steps = np.zeros((plays, trials), dtype=np.int64)
    starts = np.zeros((plays, trials), dtype=np.int64)
    for p in range(plays):
        rng = np.random.Generator(np.random.PCG64([99, p, 0]))
        rng_env = np.random.Generator(np.random.PCG64([99, p, 1]))
        cut = loop.play(
            params, make_state(cfg), g, random_starts, loop.ORDER_APPENDIX_A, True, 5000,
            True, rng, rng_env, steps[p], starts[p],
        )  # fmt: skip
        assert cut == 0
    optimum = np.abs(starts // 10 - 4) + np.abs(starts % 10 - 5)
    return steps.mean(axis=0), optimum.mean(axis=0)


def test_gpfrl_as_configured_learns_the_fixed_start_path() -> None:
    """Appendix A's GPFRL (config/gridworld.yaml): from about 45 steps in trial 1 to the
    optimal 9 within 20 trials, averaged over 20 plays (seed 99)."""
    mean, optimum = _play("gridworld", False, 20, 20)
    assert mean[0] > 2.0 * optimum[0]
    assert mean[-5:].mean() <= 1.05 * 9.0


def test_gpfrl_fuzzy_variant_learns_random_starts_in_ten_trials() -> None:
    """The benchmark's gpfrl_fuzzy variant: within 5 % of the optimum over trials 10-12
    (40 plays, seed 99); appendix A's boxes are still about 2x the optimum there."""
    mean, optimum = _play("gridworld", True, 40, 12, fuzzy=True)
    assert mean[0] > 2.0 * optimum[0]
    assert mean[9:].sum() <= 1.05 * optimum[9:].sum()
