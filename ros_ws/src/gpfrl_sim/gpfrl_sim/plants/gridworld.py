"""Grid world of section 6.2.1 (the "random walk problem") and its stochastic ("windy") variant.

Indexing follows the dissertation: a cell is ``(m, n)`` with row ``m`` and column ``n``, both
1-based, row 1 at the top (north) and column 1 at the left (west); the start is ``(1, 1)``
(state 1) and the goal ``(5, 6)`` (state 46 of eq. 6.2, ``size * (m - 1) + n``). The kernels
use the 0-based ``state_index`` ``size * (m - 1) + (n - 1)``.

Actions are appendix A's ``index`` 1..4 minus one: 0 north (m - 1), 1 east (n + 1),
2 south (m + 1), 3 west (n - 1). A move off the grid leaves the agent where it is, as
appendix A clamps the neighbour to the border. Reaching the goal ends the episode.

Stochastic variant (section 6.2.1.3): with probability ``slip`` (0.2 in the dissertation) the
agent moves in a uniformly random direction instead of the chosen one (the random direction
may be the chosen one). The column wind of Fig. 6.10 is not used: the text gives no wind
strengths, and its experiment adds the 20 % random moves and epsilon = 0.2.

Reward of GPFRL's agents (only the agent whose direction was chosen is rewarded):

* ``REWARD_CODE`` (default, appendix A): the sign of the remaining offset to the goal along
  the chosen direction, measured at the cell reached: north ``sign(m' - m_g)``, east
  ``sign(n_g - n')``, south ``sign(m_g - m')``, west ``sign(n' - n_g)``. A step towards the
  goal is +1 unless it lands on the goal's row/column (then 0); a step away, or against a
  wall, is -1.
* ``REWARD_TEXT`` (section 6.2.1.2.1's words): +1 if the step brought the agent closer to the
  goal (Manhattan distance), -1 otherwise (away, or off the grid, which leaves it in place).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from gpfrl_core.jit import kernel

NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3
ACTIONS = ("north", "east", "south", "west")

REWARD_CODE = 0  # appendix A: sign of the offset left along the chosen direction
REWARD_TEXT = 1  # section 6.2.1.2.1: +1 closer, -1 otherwise

REWARDS = {"code": REWARD_CODE, "text": REWARD_TEXT}


class GridParams(NamedTuple):
    """Section 6.2.1.2.1: a 10x10 grid, start (1, 1), goal (5, 6); ``slip`` for section 6.2.1.3."""

    size: int = 10
    start: tuple[int, int] = (1, 1)  # the cell (m, n), 1-based: row, column
    goal: tuple[int, int] = (5, 6)
    slip: float = 0.0
    reward: int = REWARD_CODE


@kernel
def state_index(m: int, n: int, size: int) -> int:
    """Eq. 6.2 minus one: the 0-based state of cell ``(m, n)``."""
    return size * (m - 1) + (n - 1)


@kernel
def move(m: int, n: int, action: int, size: int) -> tuple[int, int]:
    """Appendix A's neighbour of ``(m, n)`` in direction ``action``, held at the border."""
    if action == NORTH:
        return max(m - 1, 1), n
    if action == EAST:
        return m, min(n + 1, size)
    if action == SOUTH:
        return min(m + 1, size), n
    return m, max(n - 1, 1)


@kernel
def sign(x: int) -> float:
    """MATLAB's sign of an integer: -1, 0 or +1."""
    if x > 0:
        return 1.0
    if x < 0:
        return -1.0
    return 0.0


@kernel
def distance(m: int, n: int, p: GridParams) -> int:
    """Manhattan distance to the goal: the optimal number of steps on the deterministic grid."""
    return abs(m - p.goal[0]) + abs(n - p.goal[1])


@kernel
def agent_reward(m: int, n: int, m_new: int, n_new: int, action: int, p: GridParams) -> float:
    """Reward of the agent of ``action`` for the step ``(m, n)`` -> ``(m_new, n_new)``."""
    if p.reward == REWARD_TEXT:
        return 1.0 if distance(m_new, n_new, p) < distance(m, n, p) else -1.0
    if action == NORTH:
        return sign(m_new - p.goal[0])
    if action == EAST:
        return sign(p.goal[1] - n_new)
    if action == SOUTH:
        return sign(p.goal[0] - m_new)
    return sign(n_new - p.goal[1])


@kernel
def step(
    m: int, n: int, action: int, p: GridParams, rng: np.random.Generator
) -> tuple[int, int, float, bool]:
    """One move from ``(m, n)``: returns the new cell, the chosen agent's reward and whether the
    goal was reached. With probability ``slip`` a uniformly random direction replaces
    ``action`` (the generator is drawn only when ``slip > 0``)."""
    taken = action
    if p.slip > 0.0 and rng.random() < p.slip:
        taken = min(int(rng.random() * 4.0), 3)
    m_new, n_new = move(m, n, taken, p.size)
    r = agent_reward(m, n, m_new, n_new, action, p)
    return m_new, n_new, r, m_new == p.goal[0] and n_new == p.goal[1]


@kernel
def random_start(p: GridParams, rng: np.random.Generator) -> tuple[int, int]:
    """A start cell drawn uniformly from the cells other than the goal (section 6.2.1.2.3)."""
    cells = p.size * p.size
    goal = state_index(p.goal[0], p.goal[1], p.size)
    k = min(int(rng.random() * (cells - 1)), cells - 2)
    if k >= goal:
        k += 1
    return k // p.size + 1, k % p.size + 1


@kernel
def trial_start(p: GridParams, random_starts: bool, rng: np.random.Generator) -> tuple[int, int]:
    """A trial's start cell: :func:`random_start` if ``random_starts``, else ``p``'s start."""
    if random_starts:
        return random_start(p, rng)
    return p.start


def expected_optimal_steps(p: GridParams) -> np.ndarray:
    """Expected steps to the goal from every cell under the best policy (value iteration on
    the slipping grid; the Manhattan distance when ``slip`` = 0), shape ``(size, size)``."""
    size = p.size
    t = np.zeros((size, size))
    for _ in range(10_000):
        new = np.zeros_like(t)
        for m in range(1, size + 1):
            for n in range(1, size + 1):
                if m == p.goal[0] and n == p.goal[1]:
                    continue
                after = [t[tuple(np.subtract(move(m, n, a, size), 1))] for a in range(4)]
                mean = sum(after) / 4.0
                new[m - 1, n - 1] = 1.0 + min((1.0 - p.slip) * a + p.slip * mean for a in after)
        if np.max(np.abs(new - t)) < 1e-12:
            return new
        t = new
    return t


class GridWorld:
    """The grid world as a small class: ``reset`` and ``step``, no I/O.

    >>> world = GridWorld()
    >>> world.reset()                        # (1, 1)
    >>> (m, n), r, done = world.step(EAST)   # ((1, 2), 1.0, False)
    """

    def __init__(self, params: GridParams | None = None, seed: int | None = None) -> None:
        self.params = params or GridParams()
        p = self.params
        if p.size < 2 or not 0.0 <= p.slip <= 1.0 or p.reward not in REWARDS.values():
            raise ValueError(f"invalid grid parameters {p}")
        for m, n in (p.start, p.goal):
            if not (1 <= m <= p.size and 1 <= n <= p.size):
                raise ValueError(f"cell ({m}, {n}) is off the {p.size}x{p.size} grid")
        self.rng = np.random.Generator(np.random.PCG64(seed))
        self.m, self.n = p.start

    @property
    def cell(self) -> tuple[int, int]:
        """The current cell ``(m, n)``, 1-based."""
        return self.m, self.n

    def reset(self, random: bool = False) -> tuple[int, int]:
        """Start at the fixed start cell or, if ``random``, at a random non-goal cell."""
        if random:
            self.m, self.n = random_start(self.params, self.rng)
        else:
            self.m, self.n = self.params.start
        return self.cell

    def step(self, action: int) -> tuple[tuple[int, int], float, bool]:
        """Move in direction ``action`` (0 N, 1 E, 2 S, 3 W); returns (cell, reward, done)."""
        if action not in (NORTH, EAST, SOUTH, WEST):
            raise ValueError(f"action must be 0..3 (N, E, S, W), got {action!r}")
        self.m, self.n, r, done = step(self.m, self.n, int(action), self.params, self.rng)
        return self.cell, float(r), bool(done)
