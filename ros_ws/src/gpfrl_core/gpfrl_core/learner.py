"""The GPFRL learner: the per-step loop of Table 5.1 composed from the equation kernels, with
save and load.

One learning step has two halves, kept apart so a plant loop can sit between them:

* :func:`observe_kernel` -- fuzzify the new inputs (eq. 5.1, 5.5), predict (eq. 5.11), form the
  internal reinforcement (eq. 5.10) and update the critic (eq. 5.19) and the actor (appendix D,
  optionally with appendix B's trace);
* :func:`act_kernel` -- success and action probabilities (eq. 5.2-5.4), exploration noise
  (eq. 5.7, 5.8) and the action selection of the experiment.

Both are compiled kernels over the arrays of :class:`Params` and :class:`State`, so the ROS
node (through :class:`GPFRL`) and the compiled benchmark loops run the same code.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import tempfile
import zipfile
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import numpy.lib.format as npy
from numpy.typing import ArrayLike, NDArray

from gpfrl_core import actor, critic, exploration, fuzzy, selection
from gpfrl_core.config import LearnerConfig, load_config
from gpfrl_core.jit import kernel

POLICY_FORMAT = "gpfrl-policy/1"
#: The most rule x agent weights a policy file's learner may have (8 MiB a table; the shipped
#: learners have 16 to 162): a file that declares more is refused before anything is allocated.
MAX_POLICY_WEIGHTS = 1 << 20
#: The most characters of a policy file's text members (its configuration, the generator state).
MAX_POLICY_TEXT = 1 << 20


class PolicyFileError(ValueError):
    """A policy file cannot be read or does not hold a GPFRL policy."""


class Params(NamedTuple):
    """Fixed numbers of a learner, in the form the kernels take (built from a config)."""

    scales: NDArray[np.float64]  # (l,) factor per input
    mf_input: NDArray[np.int64]  # (n_mf,) input of each membership function
    centres: NDArray[np.float64]  # (n_mf,)
    sigmas: NDArray[np.float64]  # (n_mf,)
    shapes: NDArray[np.int64]  # (n_mf,)
    rules: NDArray[np.int64]  # (J, l) membership function of each input in each rule
    tnorm: int
    floor: float
    normalise_basis: bool
    s_kind: int
    normalise_rho: bool
    gradient: int
    trace_b: bool
    alpha: float
    w_lo: float
    w_hi: float
    rho_guard: float
    noise_credit: bool
    sign_credit: bool
    beta: float
    gamma: float
    critic_sign: float
    td_form: int
    v_lo: float
    v_hi: float
    terminal_code: bool
    start_zero: bool
    credit_previous: bool
    rule_trace: float
    actor_trace: float
    has_fixed: bool  # any weight held by a fixed prior (actor.prior[].fixed)
    fixed: NDArray[np.float64]  # (J, K) 1 where the weight is held, else 0
    w_fixed: NDArray[np.float64]  # (J, K) the held weights (the initial ones)
    mirror_w: NDArray[np.int64]  # (J K,) or (0,): each actor weight's tied partner, -1 none
    mirror_v: NDArray[np.int64]  # (J K,) or (0,): the same for the critic's weights
    noise_kind: int
    noise_scale: float
    noise_clip: float
    sigma0: float
    noise_baseline: float
    noise_correlation: float
    selection: int
    behaviours: NDArray[np.float64]  # (K, n_out)
    gain: float
    limit: float
    epsilon: float
    threshold: float
    low: float
    high: float


class State(NamedTuple):
    """Everything a learner changes while it learns (arrays, so the kernels can write them)."""

    w: NDArray[np.float64]  # (J, K) actor weights
    v: NDArray[np.float64]  # (J, K) critic weights
    g_prev: NDArray[np.float64]  # (J, K) appendix B's trace: the previous step's factor
    g: NDArray[np.float64]  # (J, K) this step's factor
    rho: NDArray[np.float64]  # (J, K) success probabilities of the last action
    M: NDArray[np.float64]  # (J,) firing strengths of the current state
    M_new: NDArray[np.float64]  # (J,) scratch: strengths of the state being observed
    trace: NDArray[np.float64]  # (J,) rules credited by the step (or their trace): critic
    e: NDArray[np.float64]  # (J, K) eligibility of each rule and agent (or its trace): actor
    x: NDArray[np.float64]  # (l,) scaled inputs
    mu: NDArray[np.float64]  # (n_mf,) membership grades
    p: NDArray[np.float64]  # (K,) prediction p_k(t)
    p_old: NDArray[np.float64]  # (K,) the latest prediction, p_k(t-1) for the next step
    r: NDArray[np.float64]  # (K,) external reinforcement of the last step
    rbar: NDArray[np.float64]  # (K,) internal reinforcement of the last step
    P: NDArray[np.float64]  # (K,) action probabilities
    sigma: NDArray[np.float64]  # (K,) noise widths
    eta: NDArray[np.float64]  # (K,) noise taken
    u: NDArray[np.float64]  # (n_out,) action values
    counters: NDArray[np.int64]  # [steps, terminal steps, chosen agent]


STATE_FIELDS = State._fields


@kernel
def _strengths(c: Params, s: State, raw: NDArray[np.float64], M: NDArray[np.float64]) -> None:
    """Eq. 5.1 and 5.5 (and 5.6 when configured) for raw inputs ``raw`` into ``M``."""
    for i in range(raw.shape[0]):
        s.x[i] = c.scales[i] * raw[i]
    fuzzy.fuzzify(s.x, c.mf_input, c.centres, c.sigmas, c.shapes, s.mu)
    fuzzy.firing_strengths(s.mu, c.rules, c.tnorm, c.floor, M)
    if c.normalise_basis:
        fuzzy.normalise_basis(M, M)


@kernel
def perceive_kernel(c: Params, s: State, raw: NDArray[np.float64]) -> None:
    """Make the state with inputs ``raw`` the current one, without learning (for loops that
    learn on one state and act on the next, as appendix A does, and for frozen policies)."""
    _strengths(c, s, raw, s.M)


@kernel
def reset_kernel(c: Params, s: State, raw: NDArray[np.float64]) -> None:
    """Start an episode in the state ``raw``: p(t-1) = its prediction (or 0), traces cleared."""
    _strengths(c, s, raw, s.M)
    critic.predictions(s.M, s.v, s.p_old)
    if c.start_zero:
        s.p_old.fill(0.0)
    s.trace.fill(0.0)
    s.e.fill(0.0)
    s.g_prev.fill(0.0)
    s.eta.fill(0.0)


@kernel
def observe_kernel(
    c: Params, s: State, raw: NDArray[np.float64], r: NDArray[np.float64], terminal: bool
) -> None:
    """One learning step on the new inputs ``raw`` with external reinforcement ``r`` (per agent).

    On a ``terminal`` step the prediction of the new state is 0 (appendix B); the state
    observed becomes the current one either way.
    """
    _strengths(c, s, raw, s.M_new)
    critic.predictions(s.M_new, s.v, s.p)
    for k in range(s.p.shape[0]):
        if terminal:
            s.p[k] = 0.0
            if c.terminal_code:
                s.p_old[k] = 0.0
        s.r[k] = r[k]
    critic.internal_reinforcement(s.r, s.p, s.p_old, c.gamma, c.td_form, s.rbar)
    credited = s.M if c.credit_previous else s.M_new
    lam = c.rule_trace
    lam_a = c.actor_trace
    for j in range(credited.shape[0]):
        s.trace[j] = lam * s.trace[j] + (1.0 - lam) * credited[j]
        for k in range(s.e.shape[1]):
            taken = s.eta[k] if c.noise_credit else 1.0
            s.e[j, k] = lam_a * s.e[j, k] + (1.0 - lam_a) * credited[j] * taken
    if not c.trace_b:
        actor.success_probabilities(s.w, c.s_kind, c.normalise_rho, s.rho)
        actor.gradient_factors(s.w, s.rho, c.s_kind, c.gradient, c.rho_guard, s.g)
    g = s.g_prev if c.trace_b else s.g
    actor.actor_update(s.w, c.alpha, s.rbar, s.e, g, c.w_lo, c.w_hi, c.mirror_w)
    if c.has_fixed:  # the reflexes of fixed priors stay as declared
        for j in range(s.w.shape[0]):
            for k in range(s.w.shape[1]):
                if c.fixed[j, k] != 0.0:
                    s.w[j, k] = c.w_fixed[j, k]
    critic.critic_update(s.v, c.beta, c.critic_sign, s.rbar, s.trace, c.v_lo, c.v_hi,
                         c.mirror_v)  # fmt: skip
    if c.trace_b:
        if terminal:
            s.g_prev.fill(0.0)
        else:
            actor.gradient_factors(s.w, s.rho, c.s_kind, c.gradient, c.rho_guard, s.g_prev)
    for k in range(s.p.shape[0]):
        s.p_old[k] = s.p[k]
    for j in range(s.M.shape[0]):
        s.M[j] = s.M_new[j]
    if terminal:
        s.trace.fill(0.0)
        s.e.fill(0.0)
        s.counters[1] += 1
    s.counters[0] += 1


@kernel
def act_kernel(c: Params, s: State, rng: np.random.Generator,
               scale: NDArray[np.float64]) -> int:  # fmt: skip
    """Choose an action in the current state; returns the chosen agent (-1: continuous).
    ``scale[k]`` multiplies agent k's exploration width (1: as configured)."""
    actor.success_probabilities(s.w, c.s_kind, c.normalise_rho, s.rho)
    actor.action_probabilities(s.M, s.rho, s.P)
    for k in range(s.P.shape[0]):
        s.sigma[k] = scale[k] * exploration.noise_width(
            c.noise_kind, s.p_old[k], s.P[k], c.sigma0, c.noise_baseline
        )
        z = rng.standard_normal() if c.noise_kind != exploration.NOISE_NONE else 0.0
        fresh = exploration.noise(s.sigma[k], z, c.noise_scale, c.noise_clip)
        s.eta[k] = exploration.correlated(s.eta[k], fresh, c.noise_correlation, c.noise_clip)
    uniform = rng.random() if c.selection == selection.ARGMAX_THRESHOLD else 0.0
    chosen = selection.select_action(
        c.selection, s.P, s.eta, c.behaviours, c.gain, c.limit, c.epsilon,
        c.threshold, c.low, c.high, uniform, s.u,
    )  # fmt: skip
    if c.sign_credit:  # eta := the sign of the action applied (actor.action_credit: sign)
        for k in range(s.eta.shape[0]):
            s.eta[k] = 1.0 if s.u[0] > 0.0 else -1.0
    s.counters[2] = chosen
    return chosen


@kernel
def step_kernel(
    c: Params,
    s: State,
    raw: NDArray[np.float64],
    r: NDArray[np.float64],
    terminal: bool,
    rng: np.random.Generator,
    scale: NDArray[np.float64],
) -> int:
    """:func:`observe_kernel` then :func:`act_kernel` in one call (one pass of Table 5.1)."""
    observe_kernel(c, s, raw, r, terminal)
    return act_kernel(c, s, rng, scale)


def initial_weights(cfg: LearnerConfig) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The actor's initial weights (``actor.init`` plus the declared priors on the rules that
    use each prior's membership function) and where fixed priors hold them (1, else 0)."""
    J, K = cfg.n_rules, len(cfg.agents)
    w = np.full((J, K), cfg.actor.init)
    fixed = np.zeros((J, K))
    rules = fuzzy.rule_grid([len(inp.mfs) for inp in cfg.inputs])
    names = [inp.name for inp in cfg.inputs]
    for prior in cfg.actor.prior:  # rules using the function get the agent's prior weight
        i = names.index(prior.input)
        offset = sum(len(inp.mfs) for inp in cfg.inputs[:i])
        where = rules[:, i] == offset + prior.mf
        k = cfg.agents.index(prior.agent)
        w[where, k] += prior.weight
        if prior.fixed:
            fixed[where, k] = 1.0
    return w, fixed


def mirror_partners(cfg: LearnerConfig,
                    untied: NDArray[np.float64] | None = None) -> NDArray[np.int64]:  # fmt: skip
    """Each weight's image under the declared ``mirror`` (flat index ``j * K + k`` of the rule
    with the paired inputs' functions swapped and the agent swapped; -1 where a weight is its
    own image, and for the weights nonzero in ``untied`` (J, K) and their images; with
    ``mirror_rules: symmetric`` also where the rule's image is another rule), or an empty array
    without ``mirror``."""
    if not cfg.mirror:
        return np.zeros(0, dtype=np.int64)
    names = [inp.name for inp in cfg.inputs]
    offsets = np.cumsum([0] + [len(inp.mfs) for inp in cfg.inputs])
    swap_input = list(range(len(names)))
    swap_agent = list(range(len(cfg.agents)))
    for a, b in cfg.mirror:
        table, index = (swap_input, names) if a in names else (swap_agent, list(cfg.agents))
        table[index.index(a)], table[index.index(b)] = index.index(b), index.index(a)
    rules = fuzzy.rule_grid([len(inp.mfs) for inp in cfg.inputs])
    local = rules - offsets[:-1]  # each rule's function of each input, from 0
    row_of = {tuple(row): j for j, row in enumerate(local.tolist())}
    K = len(cfg.agents)
    partner = np.full(len(rules) * K, -1, dtype=np.int64)
    for j, row in enumerate(local.tolist()):
        image = [0] * len(row)
        for i, m in enumerate(row):
            image[swap_input[i]] = m
        jm = row_of[tuple(image)]
        if jm != j and cfg.mirror_rules == "symmetric":
            continue
        for k in range(K):
            if (jm, swap_agent[k]) != (j, k):
                partner[j * K + k] = jm * K + swap_agent[k]
    if untied is not None:  # such a weight and its image learn apart (the image from itself)
        for a in np.flatnonzero(untied.ravel()):
            if partner[a] >= 0:
                partner[partner[a]] = -1
            partner[a] = -1
    return partner


def make_params(cfg: LearnerConfig) -> Params:
    """The kernels' form of a configuration."""
    w0, fixed = initial_weights(cfg)
    mirror_v = mirror_partners(cfg)
    mirror_w = mirror_partners(cfg, untied=fixed)  # a held weight and its image untied
    mfs = [(i, mf) for i, inp in enumerate(cfg.inputs) for mf in inp.mfs]
    inf = float("inf")
    w_lo, w_hi = cfg.actor.clamp or (-inf, inf)
    v_lo, v_hi = cfg.critic.clamp or (-inf, inf)
    sel = cfg.selection
    actor_trace = cfg.credit.actor_trace
    behaviours = (
        np.array(sel.behaviours, dtype=np.float64)
        if sel.behaviours
        else np.zeros((len(cfg.agents), 1))
    )
    return Params(
        scales=np.array([inp.scale for inp in cfg.inputs], dtype=np.float64),
        mf_input=np.array([i for i, _ in mfs], dtype=np.int64),
        centres=np.array([mf.centre for _, mf in mfs], dtype=np.float64),
        sigmas=np.array([mf.sigma for _, mf in mfs], dtype=np.float64),
        shapes=np.array([fuzzy.SHAPES[mf.shape] for _, mf in mfs], dtype=np.int64),
        rules=fuzzy.rule_grid([len(inp.mfs) for inp in cfg.inputs]),
        tnorm=fuzzy.TNORMS[cfg.firing.tnorm],
        floor=cfg.firing.floor,
        normalise_basis=cfg.firing.normalise,
        s_kind=actor.S_FUNCTIONS[cfg.actor.s_function],
        normalise_rho=cfg.actor.normalise_rho,
        gradient=actor.GRADIENTS[cfg.actor.gradient],
        trace_b=cfg.actor.trace == "appendix_b",
        alpha=cfg.actor.alpha,
        w_lo=w_lo,
        w_hi=w_hi,
        rho_guard=cfg.actor.rho_guard,
        noise_credit=cfg.actor.action_credit in ("noise", "sign"),
        sign_credit=cfg.actor.action_credit == "sign",
        beta=cfg.critic.beta,
        gamma=cfg.critic.gamma,
        critic_sign=critic.PRINTED if cfg.critic.direction == "printed" else critic.TD,
        td_form=critic.TD_FORMS[cfg.critic.td_form],
        v_lo=v_lo,
        v_hi=v_hi,
        terminal_code=cfg.critic.terminal == "code",
        start_zero=cfg.critic.start == "zero",
        credit_previous=cfg.credit.state == "previous",
        rule_trace=cfg.credit.rule_trace,
        actor_trace=cfg.credit.rule_trace if actor_trace is None else actor_trace,
        has_fixed=bool(fixed.any()),
        fixed=fixed,
        w_fixed=w0 * fixed,
        mirror_w=mirror_w,
        mirror_v=mirror_v,
        noise_kind=exploration.NOISE_WIDTHS[cfg.exploration.width],
        noise_scale=cfg.exploration.scale,
        noise_clip=cfg.exploration.clip if cfg.exploration.clip is not None else inf,
        sigma0=cfg.exploration.sigma0,
        noise_baseline=cfg.exploration.baseline,
        noise_correlation=cfg.exploration.correlation,
        selection=selection.SELECTIONS[sel.kind],
        behaviours=behaviours,
        gain=sel.gain,
        limit=sel.limit if sel.limit is not None else inf,
        epsilon=sel.epsilon,
        threshold=sel.threshold,
        low=sel.low,
        high=sel.high,
    )


def make_state(cfg: LearnerConfig) -> State:
    """A fresh state: weights at ``actor.init`` (plus any declared prior) and 0, every rule
    firing equally."""
    J, K, n_mf = cfg.n_rules, len(cfg.agents), sum(len(i.mfs) for i in cfg.inputs)
    zeros = np.zeros
    w = initial_weights(cfg)[0]
    return State(
        w=w, v=zeros((J, K)), g_prev=zeros((J, K)),
        g=zeros((J, K)), rho=zeros((J, K)), M=np.ones(J), M_new=zeros(J), trace=zeros(J),
        e=zeros((J, K)), x=zeros(len(cfg.inputs)), mu=zeros(n_mf), p=zeros(K), p_old=zeros(K),
        r=zeros(K), rbar=zeros(K), P=zeros(K), sigma=zeros(K), eta=zeros(K),
        u=zeros(cfg.selection.n_outputs), counters=np.zeros(3, dtype=np.int64),
    )  # fmt: skip


def _state_view(name: str, doc: str) -> Any:
    """A read-only attribute of a learner that is its state's array ``name`` (no copy)."""
    return property(lambda self: getattr(self.state, name), doc=doc)


class GPFRL:
    """A GPFRL learner built from a validated configuration.

    >>> learner = GPFRL(load_config("learners/khepera_appendix_d.yaml"))  # doctest: +SKIP
    >>> u = learner.reset(x0)                     # start: fuzzify x0, choose an action
    >>> u = learner.step(x1, r=[0, 0, -1, 0])     # learn from the step's outcome, act again

    ``step`` is :meth:`observe` then :meth:`act`. The arrays it exposes (``w``, ``v``, ``P``,
    ...) are views of the live state; copy them to keep a snapshot.
    """

    def __init__(self, config: LearnerConfig | Mapping[str, Any] | str | Path) -> None:
        self.config: LearnerConfig = (
            config if isinstance(config, LearnerConfig) else load_config(config)
        )
        self.params: Params = make_params(self.config)
        self.state: State = make_state(self.config)
        self.rng: np.random.Generator = np.random.Generator(np.random.PCG64(self.config.seed))
        self._r = np.zeros(self.n_agents)
        self._ones = np.ones(self.n_agents)
        self._scale = self._ones

    # --- sizes -------------------------------------------------------------------------------
    @property
    def n_inputs(self) -> int:
        return len(self.config.inputs)

    @property
    def n_rules(self) -> int:
        return self.state.w.shape[0]

    @property
    def n_agents(self) -> int:
        return self.state.w.shape[1]

    # --- learning ----------------------------------------------------------------------------
    def reset(self, x: ArrayLike) -> NDArray[np.float64]:
        """Start an episode in the state with inputs ``x``; returns the first action."""
        reset_kernel(self.params, self.state, self._inputs(x))
        return self.act()

    def observe(self, x: ArrayLike, r: ArrayLike, terminal: bool = False) -> None:
        """Learn from the step that led to inputs ``x`` with reinforcement ``r``.

        ``r`` is one number for every agent or one per agent (appendix D rewards each agent
        from its own sensor region). ``terminal`` marks a failure or the end of an episode.
        """
        observe_kernel(self.params, self.state, self._inputs(x), self._reward(r), bool(terminal))

    def act(self) -> NDArray[np.float64]:
        """Choose an action in the current state; returns a copy of the action values ``u``."""
        act_kernel(self.params, self.state, self.rng, self._scale)
        return self.state.u.copy()

    def step(self, x: ArrayLike, r: ArrayLike, terminal: bool = False) -> NDArray[np.float64]:
        """:meth:`observe` then :meth:`act`: one pass of Table 5.1's inner loop."""
        step_kernel(
            self.params, self.state, self._inputs(x), self._reward(r), bool(terminal), self.rng,
            self._scale,
        )
        return self.state.u.copy()

    def perceive(self, x: ArrayLike) -> None:
        """Make the state with inputs ``x`` the current one without learning."""
        perceive_kernel(self.params, self.state, self._inputs(x))

    def exploit(self, x: ArrayLike) -> NDArray[np.float64]:
        """The action in state ``x`` without learning (the policy frozen; noise still applies
        if the configuration has any)."""
        self.perceive(x)
        return self.act()

    # --- views -------------------------------------------------------------------------------
    w = _state_view("w", "the actor's weights w_jk (rules x agents)")
    v = _state_view("v", "the critic's weights v_jk (rules x agents)")
    M = _state_view("M", "the firing strengths M_j of the last input (eq. 5.5)")
    P = _state_view("P", "the agents' probabilities of success P_k (eq. 5.4)")
    rbar = _state_view("rbar", "the internal reinforcement rbar_k of the last step (eq. 5.10)")

    @property
    def chosen(self) -> int:
        """The agent chosen by the last action (-1 for continuous selections)."""
        return int(self.state.counters[2])

    @property
    def steps(self) -> int:
        return int(self.state.counters[0])

    def rule_probabilities(self) -> NDArray[np.float64]:
        """rho_jk of every rule and agent (eq. 5.2/5.3 as configured): the learned table."""
        rho = np.empty_like(self.state.w)
        actor.success_probabilities(
            self.state.w, self.params.s_kind, self.params.normalise_rho, rho
        )
        return rho

    # --- persistence -------------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write configuration, weights, state and random state to ``path`` atomically (a
        complete old file or a complete new one, never a torn one)."""
        path = Path(path)
        buf = io.BytesIO()
        arrays = {f"state_{name}": getattr(self.state, name) for name in STATE_FIELDS}
        np.savez(
            buf,
            format=np.array(POLICY_FORMAT),
            config=np.array(json.dumps(self.config.to_dict())),
            rng=np.array(json.dumps(self.rng.bit_generator.state)),
            **arrays,
        )
        atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load(cls, path: str | Path) -> GPFRL:
        """A learner exactly as :meth:`save` left it; it continues as the saved one would.

        Nothing in the file is trusted: its members must be exactly those :meth:`save` writes,
        each array's header (dtype, shape) is checked before its data is read (no objects, no
        pickles, the state's shapes those of the configuration, at most MAX_POLICY_WEIGHTS
        weights), and every number of the state must be finite. PolicyFileError otherwise.
        """
        path = Path(path)
        try:
            with zipfile.ZipFile(path) as zf:
                learner = cls._read_policy(zf, path)
        except PolicyFileError:
            raise
        except (OSError, ValueError, KeyError, TypeError, EOFError, RuntimeError,
                NotImplementedError, zipfile.BadZipFile, zlib.error) as exc:  # fmt: skip
            raise PolicyFileError(f"{path}: cannot load policy ({exc})") from exc
        for name in STATE_FIELDS:
            values = getattr(learner.state, name)
            if values.dtype.kind == "f" and not np.all(np.isfinite(values)):
                raise PolicyFileError(f"{path}: {name} holds values that are not finite (a "
                                      "learner that diverged)")  # fmt: skip
        if np.any(learner.state.counters[:2] < 0):
            raise PolicyFileError(f"{path}: negative step counts {learner.state.counters[:2]}")
        return learner

    @classmethod
    def _read_policy(cls, zf: zipfile.ZipFile, path: Path) -> GPFRL:
        """:meth:`load`'s reading of an open policy file."""
        names = zf.namelist()
        if "format.npy" not in names:
            raise PolicyFileError(f"{path}: not a GPFRL policy file ({POLICY_FORMAT})")
        expected = {"format.npy", "config.npy", "rng.npy"} | {
            f"state_{name}.npy" for name in STATE_FIELDS
        }
        unexpected = sorted(set(names) - expected)
        if unexpected or len(names) != len(set(names)):
            raise PolicyFileError(f"{path}: unexpected member {(unexpected or names)[0]!r}")
        missing = sorted(expected - set(names))
        if missing:
            raise PolicyFileError(f"{path}: no member {missing[0]!r}")
        if _read_text(zf, "format.npy", path) != POLICY_FORMAT:
            raise PolicyFileError(f"{path}: not a GPFRL policy file ({POLICY_FORMAT})")
        config = LearnerConfig.from_dict(json.loads(_read_text(zf, "config.npy", path)))
        weights = config.n_rules * len(config.agents)
        if weights > MAX_POLICY_WEIGHTS:
            raise PolicyFileError(f"{path}: its learner has {weights} weights, more than "
                                  f"{MAX_POLICY_WEIGHTS}")  # fmt: skip
        learner = cls(config)
        for name in STATE_FIELDS:
            target = getattr(learner.state, name)
            target[...] = _read_npy(zf, f"state_{name}.npy", path, _expect(target))
        learner.rng.bit_generator.state = json.loads(_read_text(zf, "rng.npy", path))
        return learner

    @property
    def exploration_scale(self) -> NDArray[np.float64]:
        """Factor on each agent's exploration width at the next actions (1: as configured); a
        task may set it each step (the runner copies the task's ``exploration_scale``). Set
        one number for every agent or one per agent (ValueError unless finite and >= 0)."""
        return self._scale.copy()

    @exploration_scale.setter
    def exploration_scale(self, value: float | ArrayLike) -> None:
        if isinstance(value, float | int) and value == 1.0:
            self._scale = self._ones  # (the usual case: no array to build or check)
            return
        try:
            scale = np.array(np.broadcast_to(np.asarray(value, dtype=np.float64),
                                             (self.n_agents,)))  # fmt: skip
        except (TypeError, ValueError) as exc:
            raise ValueError(f"exploration_scale: one number or one per agent "
                             f"({self.n_agents}), got {value!r}") from exc
        if not np.all(np.isfinite(scale) & (scale >= 0.0)):
            raise ValueError(f"exploration_scale must be finite and >= 0, got {scale.tolist()}")
        self._scale = scale

    # --- input checks ------------------------------------------------------------------------
    def _inputs(self, x: ArrayLike) -> NDArray[np.float64]:
        arr = np.asarray(x, dtype=np.float64)
        if arr.shape != (self.n_inputs,):
            raise ValueError(f"expected {self.n_inputs} inputs, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"inputs must be finite, got {arr.tolist()}")
        return arr

    def _reward(self, r: ArrayLike) -> NDArray[np.float64]:
        arr = np.asarray(r, dtype=np.float64)
        if arr.shape in ((), (self.n_agents,)):
            self._r[:] = arr
        else:
            raise ValueError(f"expected one reward or {self.n_agents}, got shape {arr.shape}")
        if not np.all(np.isfinite(self._r)):
            raise ValueError(f"rewards must be finite, got {self._r.tolist()}")
        return self._r


def _expect(target: NDArray[Any]) -> Callable[[tuple[int, ...], np.dtype], str | None]:
    """A header check: the shape of ``target`` and its kind and size of number."""

    def check(shape: tuple[int, ...], dtype: np.dtype) -> str | None:
        if dtype.kind != target.dtype.kind or dtype.itemsize != target.dtype.itemsize:
            return f"holds {dtype}, expected {target.dtype}"
        if shape != target.shape:
            return f"has shape {shape}, expected {target.shape}"
        return None

    return check


def _text_header(shape: tuple[int, ...], dtype: np.dtype) -> str | None:
    """A header check: one string of at most MAX_POLICY_TEXT characters."""
    if dtype.kind != "U" or shape != ():
        return f"holds {dtype} of shape {shape}, expected one string"
    if dtype.itemsize // 4 > MAX_POLICY_TEXT:
        return f"declares {dtype.itemsize // 4} characters, more than {MAX_POLICY_TEXT}"
    return None


def _read_text(zf: zipfile.ZipFile, name: str, path: Path) -> str:
    return str(_read_npy(zf, name, path, _text_header)[()])


def _read_npy(
    zf: zipfile.ZipFile,
    name: str,
    path: Path,
    check: Callable[[tuple[int, ...], np.dtype], str | None],
) -> NDArray[Any]:
    """The array of the ``.npy`` member ``name``: its header (numpy.lib.format, version 1 or
    2) is read and passed to ``check`` (an error or None) before a byte of the data, so a small
    file that declares a huge array is refused without inflating it; the data must then be
    exactly what the header declares (the zip's CRC is checked at its end)."""
    with zf.open(name) as f:
        version = npy.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = npy.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, fortran, dtype = npy.read_array_header_2_0(f)
        else:
            raise PolicyFileError(f"{path}: {name}: unsupported .npy version {version}")
        problem = (
            "holds objects or records" if dtype.hasobject or dtype.fields else check(shape, dtype)
        )
        if problem:
            raise PolicyFileError(f"{path}: {name} {problem}")
        size = math.prod(shape) * dtype.itemsize
        data = f.read(size)
        if len(data) != size or f.read(1):
            raise PolicyFileError(f"{path}: {name}: its data is not the {size} bytes declared")
    return np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")


#: The temporary files :func:`atomic_write_bytes` (``.tmp``) and the learning node's write probe
#: (``.probe``) make next to a file NAME: ``.NAME.`` + tempfile's 8 random characters + suffix.
TEMPORARY_SUFFIXES = (".tmp", ".probe")


def temporary_files(path: Path) -> list[Path]:
    """The temporaries of saves to ``path`` that never finished (a save killed half way): the
    files next to it named as :data:`TEMPORARY_SUFFIXES` says, nothing else."""
    suffixes = "|".join(re.escape(s) for s in TEMPORARY_SUFFIXES)
    pattern = re.compile(rf"\.{re.escape(path.name)}\.[a-z0-9_]{{8}}(?:{suffixes})")
    try:
        entries = list(path.parent.iterdir())
    except OSError:
        return []
    return sorted(p for p in entries
                  if pattern.fullmatch(p.name) and p.is_file() and not p.is_symlink())  # fmt: skip


def remove_temporary_files(path: Path) -> list[Path]:
    """Delete :func:`temporary_files` of ``path`` (for a writer starting up: no save of its own
    is under way); the ones removed."""
    removed = []
    for tmp in temporary_files(path):
        try:
            tmp.unlink()
        except OSError:
            continue
        removed.append(tmp)
    return removed


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder, fsync, rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=TEMPORARY_SUFFIXES[0],
                               dir=path.parent)  # fmt: skip
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), 0o644)  # mkstemp's 0600 would hide the policy from others
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
