"""What the learning node does around the learner for each task: inputs, rewards, actions.

A task file (``config/tasks/<task>.yaml``) names the learner configuration and the task's own
settings. Everything here is plain Python over numpy (no ROS), so the node, the tests and the
benchmarks share it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gpfrl_core.config import (
    ConfigError,
    LearnerConfig,
    build_dataclass,
    choices,
    load_config,
    read_yaml_mapping,
    shipped_config,
)
from gpfrl_core.performance import iae_limits, index_failed
from khepera3.robot import RING_HEADINGS_DEG

TASKS = ("khepera_avoidance", "cartpole", "dc_motor")
#: A command below this fraction of max_wheel_speed is never a stall (a slow robot is not one).
STALL_MIN_SPEED = 0.25


# --- Khepera III obstacle avoidance --------------------------------------------------------------
@dataclass(frozen=True)
class KheperaTaskConfig:
    """Section 6.2.2: clustering of the IR ring into regions, reward, wheel speeds."""

    #: Headings (degrees, counter-clockwise from forward) of the ring sensors, in the order of
    #: the driver's ``ir/proximity`` array (the first 9 of the robot's 11 readings).
    headings_deg: tuple[float, ...] = RING_HEADINGS_DEG
    #: Directions (degrees) of the regions, in the order of the learner's inputs.
    regions_deg: tuple[float, ...] = (0.0, 180.0, 90.0, -90.0)  # front, back, left, right
    #: angle_weighted: eq. 6.3, weights (90 - angle to the region's direction) over the sensors
    #: within 90 degrees; mean: appendix D's plain means over the same sensors.
    clustering: str = field(default="angle_weighted", metadata=choices("angle_weighted", "mean"))
    #: A region reading at or above this is a collision: agent k gets -1 (section 6.2.2.1).
    threshold: float = 0.15
    #: per_region: agent k is rewarded from region k alone (appendix D); shared: every agent
    #: gets -1 when any region collides.
    reward: str = field(default="per_region", metadata=choices("per_region", "shared"))
    #: Added to every agent's reward per step: progress x (commanded forward speed / max), so
    #: that travelling pays and standing still or spinning does not (0: the dissertation's).
    progress: float = 0.0
    #: Subtracted per step: turning x |left - right| / (2 max), against spinning in place.
    turning: float = 0.0
    #: The agents (indices) that receive the progress and turning terms; empty: every agent.
    progress_agents: tuple[int, ...] = ()
    #: measured: the progress terms use the wheel speeds the robot reports (the driver's
    #: ``wheel_speed``: a robot stalled against an obstacle earns nothing), falling back to the
    #: commanded ones until a report arrives; commanded: always the last command.
    progress_from: str = field(default="measured", metadata=choices("measured", "commanded"))
    #: Penalty for a stall: the robot reports less than stall_ratio of the commanded forward
    #: (or backward) speed, so it pushes against something its sensors miss; the agent of the
    #: region it drives toward (forward or backward; every agent with a shared reward) gets
    #: -stall. Needs the measured wheel speeds; 0: off (the dissertation's).
    stall: float = 0.0
    #: Measured / commanded speed below which a step is a stall (commands under
    #: STALL_MIN_SPEED x max_wheel_speed are never one).
    stall_ratio: float = 0.25
    #: Largest wheel speed (m/s); the learner's output is scaled so that eq. 6.7's
    #: (Vmax / 2) * v reaches it (appendix D: 12000 firmware units, about 0.083 m/s).
    max_wheel_speed: float = 0.0833
    #: Scale of the learner's output to eq. 6.7: wheel = u * max_wheel_speed / output_scale
    #: (appendix D's gain of 12000 with A_forward = 2.5: u = 12000 * v).
    output_scale: float = 12000.0

    def check(self, path: str, n_inputs: int) -> None:
        if len(self.regions_deg) != n_inputs:
            raise ConfigError(
                f"{path}.regions_deg: the learner has {n_inputs} inputs, "
                f"got {len(self.regions_deg)} regions"
            )
        if not self.headings_deg:
            raise ConfigError(f"{path}.headings_deg: needs the ring sensors' headings")
        if not 0.0 < self.threshold <= 1.0:
            raise ConfigError(f"{path}.threshold: must be in (0, 1], got {self.threshold}")
        if any(not 0 <= k < n_inputs for k in self.progress_agents):
            raise ConfigError(f"{path}.progress_agents: agent indices are 0..{n_inputs - 1}")
        if self.max_wheel_speed <= 0.0 or self.output_scale <= 0.0:
            raise ConfigError(f"{path}: max_wheel_speed and output_scale must be > 0")
        if self.stall < 0.0 or not 0.0 < self.stall_ratio < 1.0:
            raise ConfigError(
                f"{path}: stall must be >= 0 and stall_ratio in (0, 1), "
                f"got {self.stall} and {self.stall_ratio}"
            )


class KheperaAvoidance:
    """Regions from IR readings (eq. 6.3), per-agent rewards, wheel speeds (eq. 6.5-6.7)."""

    def __init__(self, cfg: KheperaTaskConfig) -> None:
        self.cfg = cfg
        headings = np.radians(np.asarray(cfg.headings_deg))
        weights = np.zeros((len(cfg.regions_deg), len(headings)))
        for k, direction in enumerate(np.radians(np.asarray(cfg.regions_deg))):
            angle = np.degrees(np.abs(np.angle(np.exp(1j * (headings - direction)))))
            inside = angle < 90.0
            weights[k] = np.where(inside, 90.0 - angle, 0.0)
            if cfg.clustering == "mean":
                weights[k] = inside.astype(float)
        if np.any(weights.sum(axis=1) == 0.0):
            raise ConfigError("khepera: a region has no sensor within 90 degrees")
        self.weights = weights / weights.sum(axis=1, keepdims=True)
        to = np.radians(np.asarray(cfg.regions_deg))  # the regions nearest ahead and behind
        self._front = int(np.argmax(np.cos(to)))
        self._back = int(np.argmin(np.cos(to)))
        self._last_wheels = np.zeros(2)
        self._measured: NDArray[np.float64] | None = None

    def measured_wheels(self, wheels: ArrayLike) -> None:
        """The wheel speeds [left, right] (m/s) the robot reports, for the progress terms."""
        arr = np.asarray(wheels, dtype=np.float64)
        if arr.shape == (2,) and np.all(np.isfinite(arr)):
            self._measured = arr

    @property
    def n_sensors(self) -> int:
        return self.weights.shape[1]

    def inputs(self, proximity: ArrayLike) -> NDArray[np.float64]:
        """Eq. 6.3: region readings from the normalised ring readings (the first n_sensors)."""
        ir = np.asarray(proximity, dtype=np.float64)
        if ir.shape[0] < self.n_sensors:
            raise ValueError(f"expected at least {self.n_sensors} IR readings, got {ir.shape[0]}")
        return self.weights @ np.clip(ir[: self.n_sensors], 0.0, 1.0)

    def reward(self, regions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Section 6.2.2.1's -1 per colliding region (or shared), plus the progress terms for
        the last wheel speeds (measured or commanded) and the stall penalty."""
        hit = regions >= self.cfg.threshold
        r = -hit.astype(np.float64) if self.cfg.reward == "per_region" else -float(hit.any())
        r = np.broadcast_to(r, regions.shape).astype(np.float64)
        vmax = self.cfg.max_wheel_speed
        use_measured = self.cfg.progress_from == "measured" and self._measured is not None
        left, right = self._measured if use_measured else self._last_wheels
        bonus = self.cfg.progress * (left + right) / (2.0 * vmax)
        bonus -= self.cfg.turning * abs(left - right) / (2.0 * vmax)
        if self.cfg.progress_agents:
            r[list(self.cfg.progress_agents)] += bonus
        else:
            r += bonus
        if self.cfg.stall > 0.0 and self._measured is not None:
            commanded = (self._last_wheels[0] + self._last_wheels[1]) / 2.0
            made = (self._measured[0] + self._measured[1]) / 2.0
            if abs(commanded) >= STALL_MIN_SPEED * vmax and made / commanded < self.cfg.stall_ratio:
                if self.cfg.reward == "per_region":  # the agent of the region driven toward
                    r[self._front if commanded > 0.0 else self._back] -= self.cfg.stall
                else:
                    r -= self.cfg.stall
        return r

    def wheel_speeds(self, u: ArrayLike) -> NDArray[np.float64]:
        """Eq. 6.7: [left, right] in m/s from the learner's output, limited to the maximum."""
        wheels = np.asarray(u, dtype=np.float64) * self.cfg.max_wheel_speed / self.cfg.output_scale
        wheels = np.clip(wheels, -self.cfg.max_wheel_speed, self.cfg.max_wheel_speed)
        self._last_wheels = wheels
        return wheels


# --- cart-pole ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class CartPoleTaskConfig:
    """Section 6.3.1: failure and the force."""

    x_limit: float = 2.4  # m
    theta_limit_deg: float = 12.0
    force_max: float = 10.0  # N

    def check(self, path: str, n_inputs: int) -> None:
        if n_inputs != 4:
            raise ConfigError(f"{path}: the cart-pole learner needs 4 inputs, has {n_inputs}")
        if self.x_limit <= 0.0 or self.theta_limit_deg <= 0.0 or self.force_max <= 0.0:
            raise ConfigError(f"{path}: x_limit, theta_limit_deg and force_max must be > 0")


class CartPoleBalance:
    """Inputs [x, x_dot, theta, theta_dot] (SI), failure, force (N)."""

    def __init__(self, cfg: CartPoleTaskConfig) -> None:
        self.cfg = cfg

    def failed(self, state: NDArray[np.float64]) -> bool:
        """|x| >= x_limit or |theta| >= theta_limit."""
        return bool(
            abs(state[0]) >= self.cfg.x_limit
            or abs(state[2]) >= math.radians(self.cfg.theta_limit_deg)
        )

    def force(self, u: ArrayLike) -> float:
        return float(np.clip(np.asarray(u, dtype=np.float64)[0], -self.cfg.force_max,
                             self.cfg.force_max))  # fmt: skip


# --- DC motor ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class DCMotorTaskConfig:
    """Section 6.3.2: inputs error and error rate (degrees), IAE/ITAE failure, voltage."""

    #: Failure when IAE >= iae_base + delta^2 / iae_jump_div or ITAE >= IAE_max / itae_div
    #: (eq. 6.23-6.25: 1.8, 2000, 10), the indices accumulated since the reference last
    #: changed (delta: that change, degrees).
    iae_base: float = 1.8
    iae_jump_div: float = 2000.0
    itae_div: float = 10.0
    #: Error rate input = rate_gain x change of the error (deg) per message, as appendix C.
    rate_gain: float = 1.0
    voltage_max: float = 24.0

    def check(self, path: str, n_inputs: int) -> None:
        if n_inputs != 2:
            raise ConfigError(f"{path}: the DC-motor learner needs 2 inputs, has {n_inputs}")
        if self.iae_jump_div <= 0.0 or self.itae_div <= 0.0:
            raise ConfigError(f"{path}: iae_jump_div and itae_div must be > 0")
        if self.voltage_max <= 0.0:
            raise ConfigError(f"{path}.voltage_max: must be > 0")


class DCMotorTracking:
    """Error inputs, the IAE/ITAE performance index of eq. 6.19-6.25, the voltage."""

    def __init__(self, cfg: DCMotorTaskConfig) -> None:
        self.cfg = cfg
        self.reference: float | None = None
        self.restart(0.0, 0.0)

    def restart(self, reference_deg: float, delta_deg: float) -> None:
        """A new reference segment: indices to 0, thresholds for a change of ``delta_deg``."""
        self.reference = reference_deg
        self.iae = self.itae = self.t = 0.0
        c = self.cfg
        self.iae_max, self.itae_max = iae_limits(delta_deg, c.iae_base, c.iae_jump_div, c.itae_div)
        self.e_old: float | None = None

    def inputs(self, angle_deg: float, dt: float) -> NDArray[np.float64]:
        """[error, error rate] in degrees; accumulates IAE and ITAE over ``dt`` seconds."""
        e = (self.reference or 0.0) - angle_deg
        rate = 0.0 if self.e_old is None else self.cfg.rate_gain * (e - self.e_old)
        self.e_old = e
        self.t += dt
        self.iae += abs(e) * dt
        self.itae += self.t * abs(e) * dt
        return np.array([e, rate])

    def failed(self) -> bool:
        """Eq. 6.25 as appendix C tests it (IAE or ITAE over its limit)."""
        return bool(index_failed(self.iae, self.itae, self.iae_max, self.itae_max, False))

    def voltage(self, u: ArrayLike) -> float:
        v = float(np.asarray(u, dtype=np.float64)[0])
        return float(np.clip(v, -self.cfg.voltage_max, self.cfg.voltage_max))


# --- task files ----------------------------------------------------------------------------------
_TASK_CONFIGS = {
    "khepera_avoidance": KheperaTaskConfig,
    "cartpole": CartPoleTaskConfig,
    "dc_motor": DCMotorTaskConfig,
}


@dataclass(frozen=True)
class TaskFile:
    """A task file: the task, the learner's configuration and the task's settings."""

    task: str
    learner: LearnerConfig
    settings: Any


def task_file_path(task: str) -> Path:
    """The shipped task file of ``task``."""
    if task not in TASKS:
        raise ConfigError(f"task: {task!r} is not one of {', '.join(TASKS)}")
    return shipped_config(f"tasks/{task}")


def load_task_file(source: str | Path | Mapping[str, Any]) -> TaskFile:
    """Read and validate a task file: ``task``, ``learner`` (a shipped configuration's name,
    a path relative to the file, or a mapping) and the task's ``settings``."""
    base = Path(".")
    if isinstance(source, Mapping):
        data: Any = source
        where = "task file"
    else:
        path = Path(source)
        base = path.parent
        where = str(path)
        data = read_yaml_mapping(path)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping at the top level")
    unknown = sorted(set(data) - {"task", "learner", "settings"})
    if unknown:
        raise ConfigError(f"{where}: {unknown[0]}: unknown key (known: task, learner, settings)")
    task = data.get("task")
    if task not in TASKS:
        raise ConfigError(f"{where}: task: {task!r} is not one of {', '.join(TASKS)}")
    learner_src = data.get("learner")
    try:
        if isinstance(learner_src, Mapping):
            learner = load_config(learner_src)
        elif isinstance(learner_src, str):
            candidate = base / learner_src
            learner = load_config(candidate if candidate.suffix else shipped_config(learner_src))
        else:
            raise ConfigError("learner: a configuration name, a path or a mapping is needed")
        settings = build_dataclass(_TASK_CONFIGS[task], data.get("settings") or {}, "settings")
        settings.check("settings", len(learner.inputs))
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from exc
    return TaskFile(task, learner, settings)


def make_task(tf: TaskFile) -> KheperaAvoidance | CartPoleBalance | DCMotorTracking:
    """The task object of a task file."""
    if tf.task == "khepera_avoidance":
        return KheperaAvoidance(tf.settings)
    if tf.task == "cartpole":
        return CartPoleBalance(tf.settings)
    return DCMotorTracking(tf.settings)
