"""The compiled GPFRL grid-world loop shared by the grid-world benchmark and its tests."""

from __future__ import annotations

import numpy as np

from benchmarks.gridworld_plays import Play
from gpfrl_core import actor, exploration, load_config
from gpfrl_core.config import LearnerConfig
from gpfrl_core.jit import kernel
from gpfrl_core.learner import (
    Params,
    State,
    act_kernel,
    observe_kernel,
    perceive_kernel,
    reset_kernel,
)
from gpfrl_sim.plants import gridworld

#: Orders of one step.
ORDER_APPENDIX_A = 0  # learn on the cell moved from, then make the cell reached current
ORDER_NEXT = 1  # observe the cell reached (eq. 5.10 with p(t) of the new cell), per config

ORDERS = {"appendix_a": ORDER_APPENDIX_A, "next": ORDER_NEXT}


@kernel
def act_matlab(c: Params, s: State, rng: np.random.Generator) -> int:
    """Appendix A's choice with MATLAB's ``max``, which skips NaN: as the core's
    :func:`~gpfrl_core.learner.act_kernel` (eq. 5.2-5.4, 5.7, 5.8, same draws), but an agent
    whose P_k + eta_k is NaN never wins the maximum (the core's argmax keeps a NaN first
    agent as the unique maximum for ever). Once an actor weight overflows, appendix A's
    update turns that agent's column into NaN (0 * inf), so this matters."""
    actor.success_probabilities(s.w, c.s_kind, c.normalise_rho, s.rho)
    actor.action_probabilities(s.M, s.rho, s.P)
    K = s.P.shape[0]
    for k in range(K):
        s.sigma[k] = exploration.noise_width(c.noise_kind, s.p_old[k], s.P[k], c.sigma0)
        z = rng.standard_normal() if c.noise_kind != exploration.NOISE_NONE else 0.0
        s.eta[k] = exploration.noise(s.sigma[k], z, c.noise_scale, c.noise_clip)
    uniform = rng.random()
    best = -1
    ties = 0
    top = -np.inf
    for k in range(K):
        v = s.P[k] + s.eta[k]
        if np.isnan(v):
            continue
        if best < 0 or v > top:
            best, top, ties = k, v, 1
        elif v == top:
            ties += 1
    if ties != 1 or top < c.epsilon:
        best = min(int(uniform * K), K - 1)
    s.u[0] = best
    s.counters[2] = best
    return best


@kernel
def play(
    c: Params,
    s: State,
    g: gridworld.GridParams,
    order: int,
    zero_p_at_start: bool,
    matlab_max: bool,
    t: Play,
) -> int:
    """One play ``t`` on a learner ``s``; returns the trials cut at ``t.max_steps``.

    ``ORDER_APPENDIX_A`` reproduces appendix A's step: act in cell s_t, move, then learn with
    rbar = r + gamma v(s_t) - v(s_{t-1}) credited to s_t (the predictions taken before the
    updates), and only then make s_{t+1} current. ``zero_p_at_start`` starts every trial with
    p = 0 (no exploration noise on its first step, rbar = r + gamma v(s_0) first), as
    appendix A clears p; otherwise p(t-1) is the start cell's prediction (the core's reset).
    ``ORDER_NEXT`` is the core's usual order: observe s_{t+1} (terminal at the goal).
    ``matlab_max`` selects with :func:`act_matlab` instead of the core's ``act_kernel``.
    """
    raw = np.zeros(2)
    r = np.zeros(s.p.shape[0])
    scale = np.ones(s.p.shape[0])  # exploration as configured
    cut = 0
    for trial in range(t.steps_out.shape[0]):
        m, n = gridworld.trial_start(g, t.random_starts, t.rng_env)
        t.starts_out[trial] = gridworld.state_index(m, n, g.size)
        raw[0] = m
        raw[1] = n
        reset_kernel(c, s, raw)
        if zero_p_at_start:
            s.p_old[:] = 0.0
        steps = 0
        done = False
        while not done and steps < t.max_steps:
            a = act_matlab(c, s, t.rng) if matlab_max else act_kernel(c, s, t.rng, scale)
            m_new, n_new, reward, done = gridworld.step(m, n, a, g, t.rng_env)
            r[:] = 0.0
            r[a] = reward
            steps += 1
            if order == ORDER_APPENDIX_A:
                observe_kernel(c, s, raw, r, False)
                raw[0] = m_new
                raw[1] = n_new
                perceive_kernel(c, s, raw)
            else:
                raw[0] = m_new
                raw[1] = n_new
                observe_kernel(c, s, raw, r, done)
            m, n = m_new, n_new
        if not done:
            cut += 1
        t.steps_out[trial] = steps
    return cut


def fuzzy_variant(cfg: LearnerConfig) -> LearnerConfig:
    """``gpfrl_fuzzy``: overlapping memberships (sd 0.5, a neighbour's grade e^-2) instead of
    appendix A's boxes, and the bounded actor step dS/dw with alpha = 1."""
    data = cfg.to_dict()
    for inp in data["inputs"]:
        for mf in inp["mfs"]:
            mf["sigma"] = 0.5
    data["actor"] = {**data["actor"], "gradient": "s_derivative", "alpha": 1.0}
    return load_config(data)
