"""``gpfrl/DCMotor-v0``: the geared DC motor lifting a lever (section 6.3.2,
:mod:`gpfrl_sim.plants.dc_motor`, eq. 6.13-6.18) tracking the project's square reference
(:class:`gpfrl_core.performance.Schedule`, ``dc_motor_sim``'s ``reference_period``) under the
learning node's DC-motor task (:class:`gpfrl_core.tasks.DCMotorTracking`, the IAE/ITAE failure
of eq. 6.19-6.25 with the settings of the shipped task file ``tasks/<task>.yaml``).

One step is one controller sample: the voltage is held for ``control_every`` Euler steps of
1e-5 s (1e-4 s per step by default, as ``dc_motor_sim`` steps in lock-step). The reference is
+amplitude (90 deg) in the first segment of ``segment`` s (1.5), then inverted in each next one
(-90 deg, +90 deg, ...): :func:`gpfrl_sim.plants.dc_motor.square_reference`; a segment is
``segment / period`` samples, the first of them the state the segment begins in.

Observation (float64, SI): [theta (rad, the output shaft's angle: 0 with the lever hanging
down, +pi/2 horizontal), omega (rad/s, its speed), reference (rad), error = reference - theta
(rad)]. Action: the voltage, Box(-24, 24, (1,), float64) V (the task's ``voltage_max``).
``task_settings`` changes the task file's settings (``{"itae_div": 40.0}``, any field of
:class:`~gpfrl_core.tasks.DCMotorTaskConfig` but ``period``).

Termination: the task's failure at a sample (IAE or ITAE of the current segment over its
limit, eq. 6.25 as appendix C tests it; the limits restart at each change of the reference and
at the episode's first sample, for the step it begins with). Reward: the task's, -1 on the
failing step, else 0, minus ``iae_weight`` x |error| (rad) x period (s) per step (0 by default:
the task's reward alone; with a weight w the episode's return is -w x its IAE in rad s, and -1
more if it fails). Truncation: at the last sample of segment ``segments`` - 1 (11 segments by
default, the first level and the benchmark's 10 inversions). Every episode starts at rest
hanging at 0, in segment 0 (or ``reset(options={"segment": k})``: in segment k, as the node
retries the segment that failed); nothing is random, ``reset(seed=...)`` only seeds
``np_random``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from gpfrl_core.config import ConfigError
from gpfrl_core.performance import DEG, Schedule
from gpfrl_core.tasks import (
    PLAUSIBLE_DC_ANGLE,
    PLAUSIBLE_DC_SPEED,
    DCMotorObservation,
    DCMotorTaskConfig,
    DCMotorTracking,
    load_task_file,
    shipped_task_file,
)
from gpfrl_gym import options as opt
from gpfrl_sim.plants.dc_motor import CURRENT, OMEGA, THETA, DCMotor, square_reference

#: What reset and step return.
Reset = tuple[NDArray[np.float64], dict[str, Any]]
Step = tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]
ENV_ID = "gpfrl/DCMotor-v0"
#: The shipped DC-motor task files whose settings an environment can take.
TASK_FILES = ("dc_motor", "dc_motor_printed")


def _with_settings(settings: DCMotorTaskConfig,
                   changes: Mapping[str, Any] | None) -> DCMotorTaskConfig:  # fmt: skip
    """The task's ``settings`` with option ``task_settings``'s ``changes`` (any field of
    :class:`~gpfrl_core.tasks.DCMotorTaskConfig` but ``period``, which ``control_every``
    sets), checked as a task file's are."""
    if changes is None:
        return settings
    if not isinstance(changes, Mapping):
        raise opt.refuse(ENV_ID, "task_settings", f"must be a mapping, got {changes!r}")
    fields = {f.name: f for f in dataclasses.fields(settings)}
    out = {}
    for key, value in changes.items():
        name = f"task_settings.{key}"
        if key not in fields or key == "period":
            known = ", ".join(k for k in fields if k != "period")
            raise opt.refuse(ENV_ID, name, f"unknown (known: {known})")
        if isinstance(getattr(settings, key), bool):
            out[key] = opt.flag(ENV_ID, name, value)
        else:
            out[key] = opt.number(ENV_ID, name, value)
    changed = dataclasses.replace(settings, **out)
    try:
        changed.check("task_settings", 2)
    except ConfigError as error:
        raise opt.refuse(ENV_ID, "task_settings", str(error)) from None
    return changed


class DCMotorEnv(gymnasium.Env[NDArray[np.float64], NDArray[np.float64]]):
    """The DC motor under the project's reference schedule and the task's failure (the module
    docstring)."""

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's class attribute)

    def __init__(self, segments: int = 11, segment: float = Schedule().segment,
                 amplitude: float = math.pi / 2.0, control_every: int = 10,
                 iae_weight: float = 0.0, task: str = "dc_motor",
                 task_settings: Mapping[str, Any] | None = None,
                 render_mode: str | None = None) -> None:  # fmt: skip
        opt.no_render(ENV_ID, render_mode)
        self.segments = opt.integer(ENV_ID, "segments", segments, 1)
        segment = opt.number(ENV_ID, "segment", segment, above=0.0)
        self.amplitude = opt.number(ENV_ID, "amplitude", amplitude, above=0.0,
                                    maximum=math.pi)  # fmt: skip
        control_every = opt.integer(ENV_ID, "control_every", control_every, 1)
        self.iae_weight = opt.number(ENV_ID, "iae_weight", iae_weight, minimum=0.0)
        task = opt.choice(ENV_ID, "task", task, TASK_FILES)
        self.plant = DCMotor(control_every=control_every)
        self.period = self.plant.period
        self.samples = Schedule(segment).samples(self.period)  # per segment
        if self.samples < 2 or abs(self.samples * self.period - segment) > 1e-9 * segment:
            raise opt.refuse(ENV_ID, "segment", f"{segment:g} s is not a whole number (>= 2) of "
                             f"periods of {self.period:g} s")  # fmt: skip
        try:
            settings = load_task_file(shipped_task_file(task)).settings
        except ConfigError as error:
            raise opt.refuse(ENV_ID, "task", str(error)) from None
        self.settings = _with_settings(dataclasses.replace(settings, period=self.period),
                                       task_settings)  # fmt: skip
        self.task = DCMotorTracking(self.settings)
        self.render_mode = render_mode
        v = self.settings.voltage_max
        self.action_space = spaces.Box(-v, v, (1,), np.float64)
        bound = np.array([PLAUSIBLE_DC_ANGLE, PLAUSIBLE_DC_SPEED, self.amplitude,
                          PLAUSIBLE_DC_ANGLE + self.amplitude])  # fmt: skip
        self.observation_space = spaces.Box(-bound, bound, dtype=np.float64)
        self._sample: int | None = None  # samples since the reset; None: reset() first
        self._first = 0  # the episode's first segment
        self._over = False
        self._x = np.zeros(2)

    def _observe(self) -> NDArray[np.float64]:
        """The state as the task sees it (its indices advance) and the observation."""
        assert self._sample is not None
        theta, omega = float(self.plant.state[THETA]), float(self.plant.state[OMEGA])
        ref = square_reference(self._segment(), self.amplitude)
        time = self._sample * self.period
        self._x = self.task.observe(DCMotorObservation(time, theta, omega, ref))
        return np.array([theta, omega, ref, ref - theta])

    def _segment(self) -> int:
        assert self._sample is not None
        return self._first + self._sample // self.samples

    def _info(self, voltage: float) -> dict[str, Any]:
        t = self.task
        return {
            "time": self._sample * self.period,  # s since the reset
            "segment": self._segment(),
            "voltage": voltage,  # V applied in the step
            "current": float(self.plant.state[CURRENT]),  # A
            "error_deg": float(self._x[0]),  # the learner's inputs (gpfrl_core.performance)
            "error_rate": float(self._x[1]),  # units of rate_unit deg/s
            "iae": t.iae / DEG,  # rad s since the reference last changed
            "itae": t.itae / DEG,  # rad s^2
            "iae_max": t.iae_max / DEG,
            "itae_max": t.itae_max / DEG,
        }

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> Reset:  # fmt: skip
        """A new trial at rest, hanging at 0, in segment 0 (or ``options["segment"]``)."""
        super().reset(seed=seed)
        chosen = opt.reset_options(ENV_ID, options, ("segment",))
        first = chosen.get("segment", 0)
        if isinstance(first, bool) or not isinstance(first, int) or not 0 <= first < self.segments:
            raise opt.OptionError(f"{ENV_ID}: reset option 'segment': an integer in 0.."
                                  f"{self.segments - 1}, got {first!r}")  # fmt: skip
        self.plant.reset()
        self.task.reset()
        self._first, self._sample, self._over = first, 0, False
        return self._observe(), self._info(0.0)

    def step(self, action: NDArray[np.float64]) -> Step:
        """One controller sample under the voltage ``action`` [V]."""
        if self._sample is None or self._over:
            raise RuntimeError(f"{ENV_ID}: call reset() before step() (after a failure too)")
        a = opt.action(ENV_ID, action, 1, "voltage (V)")
        voltage = self.task.voltage(a)
        self.plant.step(voltage)
        self._sample += 1
        obs = self._observe()
        terminated = self.task.failed(self._x)
        reward = self.task.reward(self._x) - self.iae_weight * abs(obs[3]) * self.period
        last = (self.segments - self._first) * self.samples - 1
        truncated = not terminated and self._sample >= last
        self._over = terminated
        return obs, float(reward), terminated, truncated, self._info(voltage)


__all__ = ["ENV_ID", "TASK_FILES", "DCMotorEnv"]
