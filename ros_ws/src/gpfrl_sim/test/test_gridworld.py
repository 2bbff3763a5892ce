"""The grid world of section 6.2.1 (the learning checks on it: tests/test_gridworld_learning.py)."""

from __future__ import annotations

import numpy as np
import pytest

from gpfrl_sim.plants import gridworld
from gpfrl_sim.plants.gridworld import EAST, NORTH, SOUTH, WEST, GridParams, GridWorld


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
