"""Tabular baselines of the grid-world experiment (section 6.2.1, appendix A), compiled.

Appendix A's "SARSA" and "Q-learning" are not the textbook action-value methods: both keep
one value V per cell, with V(goal) = 1 standing in for the goal's reward of 1 (it is never
updated, the episode ends there), look at the values of the four neighbours, and move to the
unique best one with probability 1 - epsilon (otherwise, or on a tie, in a random direction).
They differ only in the target of the update of the cell moved from:

* ``VALUE_SARSA``: V(s) += alpha (gamma V(s') - V(s)), s' the cell reached;
* ``VALUE_Q``: V(s) += alpha (gamma max_a V(neighbour_a(s)) - V(s)).

Appendix A's Q-learning test reads ``rand(1) < epsilon >= 0``, which is always true (either
0 >= 0 or 1 >= 0): as printed it never explores on a unique maximum. ``greedy_as_printed``
reproduces that; the default reads it as the SARSA listing's ``rand(1) - epsilon >= 0``,
the epsilon-greedy policy the text describes.

The textbook methods on Q(s, a) with r = 1 on reaching the goal and 0 otherwise, epsilon-greedy
with random ties, are kept as separately named variants: ``ACTION_SARSA`` and ``ACTION_Q``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from benchmarks.gridworld_plays import Play
from gpfrl_core.jit import kernel
from gpfrl_sim.plants import gridworld

VALUE_SARSA = 0  # appendix A's SARSA listing
VALUE_Q = 1  # appendix A's Q-learning listing
ACTION_SARSA = 2  # textbook SARSA on Q(s, a)
ACTION_Q = 3  # textbook Q-learning on Q(s, a)

METHODS = {
    "sarsa": VALUE_SARSA,
    "q_learning": VALUE_Q,
    "sarsa_qsa": ACTION_SARSA,
    "q_learning_qsa": ACTION_Q,
}


@kernel
def choose(
    values: NDArray[np.float64], epsilon: float, greedy: bool, rng: np.random.Generator
) -> int:
    """Appendix A's choice: the unique maximum when a uniform draw passes epsilon (always when
    ``greedy``), else a uniformly random direction."""
    best = 0
    ties = 1
    for k in range(1, values.shape[0]):
        if values[k] > values[best]:
            best = k
            ties = 1
        elif values[k] == values[best]:
            ties += 1
    if ties == 1 and (greedy or rng.random() - epsilon >= 0.0):
        return best
    return min(int(rng.random() * values.shape[0]), values.shape[0] - 1)


@kernel
def neighbour_values(
    V: NDArray[np.float64], m: int, n: int, size: int, out: NDArray[np.float64]
) -> None:
    """Appendix A's ``choices``: the values of the four neighbours (held at the border)."""
    for a in range(4):
        mm, nn = gridworld.move(m, n, a, size)
        out[a] = V[gridworld.state_index(mm, nn, size)]


@kernel
def play(
    kind: int,
    g: gridworld.GridParams,
    alpha: float,
    gamma: float,
    epsilon: float,
    greedy_as_printed: bool,
    t: Play,
) -> int:
    """One play ``t`` of method ``kind`` from fresh values; returns the trials cut at
    ``t.max_steps``."""
    cells = g.size * g.size
    goal = gridworld.state_index(g.goal[0], g.goal[1], g.size)
    V = np.zeros(cells)
    V[goal] = 1.0
    Q = np.zeros((cells, 4))
    choices = np.zeros(4)
    cut = 0
    for trial in range(t.steps_out.shape[0]):
        m, n = gridworld.trial_start(g, t.random_starts, t.rng_env)
        s = gridworld.state_index(m, n, g.size)
        t.starts_out[trial] = s
        steps = 0
        done = False
        a = 0
        if kind == ACTION_SARSA:
            a = choose(Q[s], epsilon, False, t.rng)
        while not done and steps < t.max_steps:
            steps += 1
            if kind < ACTION_SARSA:  # appendix A's value grid
                neighbour_values(V, m, n, g.size, choices)
                greedy = greedy_as_printed and kind == VALUE_Q
                a = choose(choices, epsilon, greedy, t.rng)
                m, n, _, done = gridworld.step(m, n, a, g, t.rng_env)
                s_new = gridworld.state_index(m, n, g.size)
                target = np.max(choices) if kind == VALUE_Q else V[s_new]
                V[s] += alpha * (gamma * target - V[s])
            else:
                if kind == ACTION_Q:
                    a = choose(Q[s], epsilon, False, t.rng)
                m, n, _, done = gridworld.step(m, n, a, g, t.rng_env)
                s_new = gridworld.state_index(m, n, g.size)
                a_new = 0
                if done:
                    target = 1.0
                elif kind == ACTION_Q:
                    target = gamma * np.max(Q[s_new])
                else:
                    a_new = choose(Q[s_new], epsilon, False, t.rng)
                    target = gamma * Q[s_new, a_new]
                Q[s, a] += alpha * (target - Q[s, a])
                a = a_new
            s = s_new
        if not done:
            cut += 1
        t.steps_out[trial] = steps
    return cut
