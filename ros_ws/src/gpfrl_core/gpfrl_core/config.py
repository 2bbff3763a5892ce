"""Validated configuration of a GPFRL learner.

A learner is described by a plain mapping (a YAML file or a dict) that mirrors
:class:`LearnerConfig`. Unknown keys, wrong types, impossible values and sizes that do not match
are refused with a :class:`ConfigError` naming the offending key (``actor.alpha``,
``inputs[2].mfs[0].sigma``, ...).

Every point where the dissertation's text and its code disagree is an option here. The defaults
follow appendix D (the Khepera III learner, the product's main task), the one complete program
that agrees with the text on the T-norm (product, eq. 5.5) and the S-function (eq. 5.3); each
experiment's YAML file under ``learners/`` sets what its own appendix does.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml


class ConfigError(ValueError):
    """A configuration value is missing, unknown, of the wrong type or out of range."""


def choices(*names: str) -> dict[str, tuple[str, ...]]:
    """Field metadata: the values a string option may take."""
    return {"choices": names}


@dataclass(frozen=True)
class MembershipConfig:
    """One Gaussian membership function of eq. 5.1."""

    shape: str = field(metadata=choices("left", "centre", "right"))
    centre: float
    sigma: float

    def check(self, path: str) -> None:
        if self.sigma <= 0.0:
            raise ConfigError(f"{path}.sigma: must be > 0, got {self.sigma}")


@dataclass(frozen=True)
class InputConfig:
    """An input x_i: its name, the factor applied to the raw value, its membership functions."""

    name: str
    mfs: tuple[MembershipConfig, ...]
    #: x_i = scale * raw value (e.g. 57.2958 to fuzzify an angle given in radians in degrees).
    scale: float = 1.0

    def check(self, path: str) -> None:
        if not self.mfs:
            raise ConfigError(f"{path}.mfs: needs at least one membership function")
        for m, mf in enumerate(self.mfs):
            mf.check(f"{path}.mfs[{m}]")
        if self.scale == 0.0:
            raise ConfigError(f"{path}.scale: must not be 0")


@dataclass(frozen=True)
class FiringConfig:
    """Rule firing strengths M_j (eq. 5.5, 5.6)."""

    #: product: eq. 5.5 and appendix D; min: appendix B.
    tnorm: str = field(default="product", metadata=choices("product", "min"))
    #: Lower bound of every M_j (appendix B: 1e-6).
    floor: float = 0.0
    #: Use the fuzzy basis functions of eq. 5.6 (M_j / sum M_j) everywhere; the appendices
    #: use the raw strengths.
    normalise: bool = False

    def check(self, path: str) -> None:
        if not 0.0 <= self.floor < 1.0:
            raise ConfigError(f"{path}.floor: must be in [0, 1), got {self.floor}")


@dataclass(frozen=True)
class PriorConfig:
    """Declared prior knowledge: ``weight`` added to the initial weight of ``agent`` in every
    rule that uses membership function ``mf`` (0-based) of input ``input``; with ``fixed``
    those weights are a reflex that learning never changes."""

    input: str
    mf: int
    agent: str
    weight: float
    fixed: bool = False


@dataclass(frozen=True)
class ActorConfig:
    """The actor (eq. 5.2-5.4) and its update (appendices A, B, D)."""

    #: Actor learning rate alpha (Table 6.4: 7).
    alpha: float = 7.0
    #: logistic: eq. 5.3; signed: appendix B's 2 / (1 + e^-w) - 1.
    s_function: str = field(default="logistic", metadata=choices("logistic", "signed"))
    #: Normalise S over the rules as eq. 5.2 prints; all appendices use S alone, and the
    #: action magnitudes of eq. 6.5-6.7 assume it.
    normalise_rho: bool = False
    #: Factor of the step: code = (1/rho) e^-w (appendix D); sum_s = that times sum_j S
    #: (appendix A, eq. 5.29); s_derivative = dS/dw (bounded); one = 1.
    gradient: str = field(default="code", metadata=choices("code", "sum_s", "s_derivative", "one"))
    #: appendix_b: the factor is the one computed after the previous step (zeroed at failure).
    trace: str = field(default="none", metadata=choices("none", "appendix_b"))
    #: Weights limited to [lo, hi] (appendix D: +-5, appendix B: +-10); null for none.
    clamp: tuple[float, float] | None = (-5.0, 5.0)
    #: Initial weight of every rule and agent (all appendices: 0).
    init: float = 0.0
    #: Keep |rho| >= rho_guard in 1/rho; 0 leaves the division as the code has it.
    rho_guard: float = 0.0
    #: Declared prior knowledge added to ``init`` (reported apart from learning from scratch;
    #: Table 6.9 marks GPFRL as using a-priori knowledge); empty: none.
    prior: tuple[PriorConfig, ...] = ()
    #: none: as printed; noise: the eligibility of each rule is multiplied by the exploration
    #: noise eta_k the agent took (the credit of Barto et al.'s ASE), so that the step favours
    #: the deviation that was followed by a better outcome; sign: the same with eta_k := the
    #: sign of the action applied (+1 for ``high``, -1 for ``low``: the credit of a
    #: ``bang_bang`` agent that has no noise, the DC motor's voltage).
    action_credit: str = field(default="none", metadata=choices("none", "noise", "sign"))

    def check(self, path: str) -> None:
        if self.alpha < 0.0:
            raise ConfigError(f"{path}.alpha: must be >= 0, got {self.alpha}")
        _check_clamp(self.clamp, f"{path}.clamp")
        if self.rho_guard < 0.0:
            raise ConfigError(f"{path}.rho_guard: must be >= 0, got {self.rho_guard}")


@dataclass(frozen=True)
class CriticConfig:
    """The critic (eq. 5.10, 5.11, 5.19)."""

    #: Critic learning rate beta' (Table 6.4: 0.03).
    beta: float = 0.03
    #: Discount factor gamma (Table 6.4: 0.95).
    gamma: float = 0.95
    #: printed: v -= beta rbar M (eq. 5.19, every appendix); td: v += beta rbar M.
    direction: str = field(default="printed", metadata=choices("printed", "td"))
    #: text: r + gamma p(t) - p(t-1) (eq. 5.10); appendix_c: r + gamma (p(t) - p(t-1)).
    td_form: str = field(default="text", metadata=choices("text", "appendix_c"))
    #: Critic weights limited to [lo, hi] (appendix D: +-10); null for none.
    clamp: tuple[float, float] | None = (-10.0, 10.0)
    #: On a terminal step: code zeroes both predictions, so rbar = r (appendix B);
    #: td zeroes the terminal prediction only, so rbar = r - p(t-1).
    terminal: str = field(default="code", metadata=choices("code", "td"))
    #: p(t-1) at the start of an episode: prediction = the start state's (appendix B, TD);
    #: zero (appendix A).
    start: str = field(default="prediction", metadata=choices("prediction", "zero"))

    def check(self, path: str) -> None:
        if self.beta < 0.0:
            raise ConfigError(f"{path}.beta: must be >= 0, got {self.beta}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ConfigError(f"{path}.gamma: must be in [0, 1], got {self.gamma}")
        _check_clamp(self.clamp, f"{path}.clamp")


@dataclass(frozen=True)
class CreditConfig:
    """Which rules a step's reinforcement is credited to."""

    #: observed: the rules of the state just observed (every appendix: on a failure that is
    #: the reset state); previous: the rules of the state the action was chosen in.
    state: str = field(default="observed", metadata=choices("observed", "previous"))
    #: Decay lambda of traces over recently fired rules (Barto et al. 1983's form):
    #: e <- lambda e + (1 - lambda) M (times the exploration taken, for the actor); 0: no trace.
    rule_trace: float = 0.0
    #: Decay of the actor's trace alone (its eligibility e_jk); null: ``rule_trace``, one decay
    #: for the critic's trace and the actor's.
    actor_trace: float | None = None

    def check(self, path: str) -> None:
        if not 0.0 <= self.rule_trace < 1.0:
            raise ConfigError(f"{path}.rule_trace: must be in [0, 1), got {self.rule_trace}")
        if self.actor_trace is not None and not 0.0 <= self.actor_trace < 1.0:
            raise ConfigError(f"{path}.actor_trace: must be in [0, 1) or null, got "
                              f"{self.actor_trace}")  # fmt: skip


@dataclass(frozen=True)
class ExplorationConfig:
    """The stochastic noise generator (eq. 5.7, 5.8)."""

    #: none: appendix D; text: eq. 5.8 on p; table_5_1: on P; appendix_a: 2 logsig(p) - 1;
    #: appendix_b: 1 / (1 + e^(2p)); constant: sigma0; predicted_failure: sigma0 times the
    #: failure the critic predicts, clip(-p, 0, 1) (exploration that fades where it is safe).
    width: str = field(
        default="none",
        metadata=choices(
            "none", "text", "table_5_1", "appendix_a", "appendix_b", "constant",
            "predicted_failure",
        ),
    )  # fmt: skip
    #: Factor on the noise (appendix B: 0.1).
    scale: float = 1.0
    #: |eta| limited to clip (appendix A: 1); null for none.
    clip: float | None = None
    #: Width of the constant generator, and the largest of predicted_failure.
    sigma0: float = 0.0
    #: predicted_failure explores as the critic's prediction falls below this (0: only where
    #: it predicts failure; a task that rewards progress can explore where progress stops).
    baseline: float = 0.0
    #: Correlation of the noise from step to step (0: none, a fresh draw each step, eq. 5.7):
    #: eta_k = correlation x eta_k(t-1) + sqrt(1 - correlation^2) x the new draw, so that with
    #: a constant width a deviation lasts about 1 / (1 - correlation) steps (a turn held for
    #: a second instead of a jitter that averages out) and keeps the width sigma0.
    correlation: float = 0.0

    def check(self, path: str) -> None:
        if not 0.0 <= self.correlation < 1.0:
            raise ConfigError(f"{path}.correlation: must be in [0, 1), got {self.correlation}")
        if self.clip is not None and self.clip <= 0.0:
            raise ConfigError(f"{path}.clip: must be > 0 or null, got {self.clip}")
        if self.sigma0 < 0.0:
            raise ConfigError(f"{path}.sigma0: must be >= 0, got {self.sigma0}")


@dataclass(frozen=True)
class SelectionConfig:
    """How P_k + eta_k becomes an action."""

    #: argmax: Table 5.1; argmax_threshold: appendix A; behaviour_mix: appendix D;
    #: signed: appendix B; bang_bang: appendix C.
    kind: str = field(
        metadata=choices("argmax", "argmax_threshold", "behaviour_mix", "signed", "bang_bang")
    )
    #: behaviour_mix: one behaviour vector A_k per agent (appendix D: (2.5, 2.5), (-1, -1),
    #: (-1, 1), (1, -1)).
    behaviours: tuple[tuple[float, ...], ...] = ()
    #: behaviour_mix and signed: factor on the output (appendix D: 12000, appendix B: 10).
    gain: float = 1.0
    #: behaviour_mix and signed: |u| limited to limit; null for none.
    limit: float | None = None
    #: argmax_threshold: a maximum below epsilon picks a random agent (appendix A: 0.01).
    epsilon: float = 0.0
    #: bang_bang: u = high if P + eta > threshold else low (appendix C: 0.5, +-24 V).
    threshold: float = 0.5
    low: float = -1.0
    high: float = 1.0

    def check(self, path: str, n_agents: int) -> None:
        if self.kind == "behaviour_mix":
            if len(self.behaviours) != n_agents:
                raise ConfigError(
                    f"{path}.behaviours: needs one vector per agent ({n_agents}), "
                    f"got {len(self.behaviours)}"
                )
            widths = {len(b) for b in self.behaviours}
            if len(widths) != 1 or 0 in widths:
                raise ConfigError(f"{path}.behaviours: vectors must share one non-zero length")
        elif self.behaviours:
            raise ConfigError(f"{path}.behaviours: only used by kind behaviour_mix")
        if self.kind in ("signed", "bang_bang") and n_agents != 1:
            raise ConfigError(f"{path}.kind: {self.kind} needs exactly one agent, got {n_agents}")
        if self.kind in ("argmax", "argmax_threshold") and n_agents < 2:
            raise ConfigError(f"{path}.kind: {self.kind} needs at least two agents")
        if self.limit is not None and self.limit <= 0.0:
            raise ConfigError(f"{path}.limit: must be > 0 or null, got {self.limit}")

    @property
    def n_outputs(self) -> int:
        return len(self.behaviours[0]) if self.kind == "behaviour_mix" else 1


@dataclass(frozen=True)
class LearnerConfig:
    """A whole GPFRL learner: inputs and rules, agents, actor, critic, exploration, selection."""

    inputs: tuple[InputConfig, ...]
    #: One agent per action (names); P_k, rbar_k, w[:, k] and v[:, k] belong to agent k.
    agents: tuple[str, ...]
    selection: SelectionConfig
    firing: FiringConfig = FiringConfig()
    actor: ActorConfig = ActorConfig()
    critic: CriticConfig = CriticConfig()
    credit: CreditConfig = CreditConfig()
    exploration: ExplorationConfig = ExplorationConfig()
    #: Seed of the learner's random generator (exploration and random picks).
    seed: int = 0
    #: Declared symmetry: pairs of names (two inputs, or two agents) that swap in the mirror
    #: image of a state (a robot symmetric left to right: [front_left, front_right],
    #: [turn_left, turn_right]). Each actor and critic weight is tied to its image's (the rule
    #: with the paired inputs' functions swapped, the agent swapped): every step teaches both.
    #: Weights held by a fixed prior, and their images, are not tied. Empty: none.
    mirror: tuple[tuple[str, str], ...] = ()
    #: Which rules ``mirror`` ties: ``all``, each rule to its image; ``symmetric``, only within
    #: the rules that are their own image (paired inputs on the same function: nothing near on
    #: either side, or near on both), where a symmetric robot has no reason to prefer a side.
    mirror_rules: str = field(default="all", metadata=choices("all", "symmetric"))

    def __post_init__(self) -> None:
        if not self.inputs:
            raise ConfigError("inputs: needs at least one input")
        for i, inp in enumerate(self.inputs):
            inp.check(f"inputs[{i}]")
        names = [inp.name for inp in self.inputs]
        if len(set(names)) != len(names):
            raise ConfigError(f"inputs: names must be unique, got {names}")
        if not self.agents or len(set(self.agents)) != len(self.agents):
            raise ConfigError(f"agents: needs one or more unique names, got {list(self.agents)}")
        self.firing.check("firing")
        self.actor.check("actor")
        self.critic.check("critic")
        self.credit.check("credit")
        self.exploration.check("exploration")
        self.selection.check("selection", len(self.agents))
        if self.actor.action_credit == "sign" and self.exploration.correlation > 0.0:
            raise ConfigError("exploration.correlation: needs the noise itself, which "
                              "actor.action_credit: sign replaces by the action's sign")
        if self.actor.action_credit == "sign" and self.selection.kind not in ("bang_bang",
                                                                               "signed"):
            raise ConfigError("actor.action_credit: sign needs a one-output selection "
                              f"(bang_bang or signed), not {self.selection.kind!r}")
        for n, prior in enumerate(self.actor.prior):
            where = f"actor.prior[{n}]"
            inp = next((i for i in self.inputs if i.name == prior.input), None)
            if inp is None:
                raise ConfigError(f"{where}.input: no input named {prior.input!r}")
            if not 0 <= prior.mf < len(inp.mfs):
                raise ConfigError(f"{where}.mf: input {prior.input!r} has {len(inp.mfs)} functions")
            if prior.agent not in self.agents:
                raise ConfigError(f"{where}.agent: no agent named {prior.agent!r}")
        if self.seed < 0:
            raise ConfigError(f"seed: must be >= 0, got {self.seed}")
        self._check_mirror()

    def _check_mirror(self) -> None:
        inputs = {inp.name: inp for inp in self.inputs}
        seen: set[str] = set()
        for n, pair in enumerate(self.mirror):
            where = f"mirror[{n}]"
            if len(pair) != 2 or pair[0] == pair[1]:
                raise ConfigError(f"{where}: needs two different names, got {list(pair)}")
            if seen & set(pair):
                raise ConfigError(f"{where}: {sorted(seen & set(pair))[0]!r} is paired twice")
            seen |= set(pair)
            if all(name in inputs for name in pair):
                a, b = (inputs[name] for name in pair)
                if len(a.mfs) != len(b.mfs):
                    raise ConfigError(f"{where}: inputs {pair[0]!r} and {pair[1]!r} need as "
                                      "many membership functions")  # fmt: skip
            elif not all(name in self.agents for name in pair):
                raise ConfigError(f"{where}: {list(pair)} are not two inputs nor two agents")

    @property
    def n_rules(self) -> int:
        return math.prod(len(inp.mfs) for inp in self.inputs)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> LearnerConfig:
        """Build and validate a configuration from a plain mapping."""
        result = build_dataclass(cls, data, "")
        assert isinstance(result, LearnerConfig)
        return result

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain lists and dicts (YAML and JSON safe)."""
        return _plain(dataclasses.asdict(self))

    def replace(self, **sections: Any) -> LearnerConfig:
        """A copy with whole keys or nested keys replaced: ``replace(actor={"alpha": 1.0})``."""
        data = self.to_dict()
        for key, value in sections.items():
            if isinstance(value, Mapping) and isinstance(data.get(key), dict):
                data[key] = {**data[key], **value}
            else:
                data[key] = value
        return LearnerConfig.from_dict(data)


def read_yaml_mapping(path: Path) -> Mapping[str, Any]:
    """The mapping at the top of a YAML file, or a ConfigError naming the file."""
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def load_config(source: str | Path | Mapping[str, Any]) -> LearnerConfig:
    """Read a configuration from a YAML file (path) or a mapping, and validate it."""
    if isinstance(source, Mapping):
        return LearnerConfig.from_dict(source)
    path = Path(source)
    data = read_yaml_mapping(path)
    try:
        return LearnerConfig.from_dict(data)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


def _check_clamp(clamp: tuple[float, float] | None, path: str) -> None:
    if clamp is not None and not clamp[0] < clamp[1]:
        raise ConfigError(f"{path}: needs [lo, hi] with lo < hi, got {list(clamp)}")


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def build_dataclass(cls: type, data: Any, path: str) -> Any:
    """An instance of the config dataclass ``cls`` from a mapping, errors naming ``path``."""
    where = path or "configuration"
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(
            f"{_join(path, str(unknown[0]))}: unknown key (known: {', '.join(fields)})"
        )
    hints = typing.get_type_hints(cls)
    kwargs: dict[str, Any] = {}
    for name, f in fields.items():
        key_path = _join(path, name)
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{key_path}: missing")
            continue
        value = _convert(data[name], hints[name], key_path)
        choices = f.metadata.get("choices")
        if choices and value not in choices:
            raise ConfigError(f"{key_path}: {value!r} is not one of {', '.join(choices)}")
        kwargs[name] = value
    try:
        return cls(**kwargs)
    except TypeError as exc:  # pragma: no cover - guarded by the checks above
        raise ConfigError(f"{where}: {exc}") from exc


def _convert(value: Any, tp: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _convert(value, inner, path)
    if dataclasses.is_dataclass(tp):
        return build_dataclass(tp, value, path)  # type: ignore[arg-type]
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}: expected a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{path}: expected {len(args)} values, got {len(value)}")
        return tuple(
            _convert(v, a, f"{path}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True))
        )
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{path}: must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        return value
    raise TypeError(f"unsupported field type {tp!r} at {path}")  # pragma: no cover


def shipped_file(folder: str, name: str) -> Path:
    """``<folder>/<name>.yaml`` of the installed gpfrl_core package (its share folder, found
    through the ament index); ConfigError when it is not there."""
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    if not name or "/" in name or "\\" in name or name.startswith("."):
        raise ConfigError(f"{folder}: {name!r} is not the name of a shipped file")
    try:
        share = Path(get_package_share_directory("gpfrl_core"))
    except (PackageNotFoundError, ValueError) as error:
        raise ConfigError(f"gpfrl_core: not found by the ament index ({error})") from None
    path = share / folder / f"{name}.yaml"
    if not path.is_file():
        known = sorted(f.stem for f in (share / folder).glob("*.yaml"))
        raise ConfigError(f"{folder}: no shipped file {name!r} (shipped: {', '.join(known)})")
    return path


def shipped_learner(name: str) -> Path:
    """A learner configuration shipped with the package: ``learners/<name>.yaml``."""
    return shipped_file("learners", name)
