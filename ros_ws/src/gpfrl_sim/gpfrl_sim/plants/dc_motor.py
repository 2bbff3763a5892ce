"""DC motor with a gear head lifting a lever: the dissertation's eq. 6.13-6.18 (section 6.3.2).

State ``[theta, omega, current]``: the *output-shaft* angle (rad; 0 with the lever hanging
straight down, positive turning towards +90 deg, where the lever is horizontal), the output
shaft's speed (rad/s) and the armature current (A). Voltage in V, limited to +-``v_max``
(24 V). Euler integration with step ``tau`` = 1e-5 s in the order of eq. 6.16-6.18 and
appendix C's ``DCMotor::run``: every derivative is taken from the old state.

Model (Table 6.10 constants, motor side; ``N`` the gear ratio, motor speed = N omega):

* eq. 6.13: di/dt = (V - Re i - Ke N omega) / L
* eq. 6.14: d(N omega)/dt = (Kt i - D N omega - T / N) / J_m, where T = M g d sin(theta) is the
  load torque at the output shaft (appendix C's ``motor_mass``) and J_m is the rotor inertia J
  of Table 6.10, plus M d^2 / N^2 when ``reflect_inertia`` is set.

Gear ratio (the dissertation mentions a gear head but gives no ratio). The stall torque of the
bare motor at 24 V is Kt 24 / Re = 1.017 N m, below the 0.5 kg x 9.8 m/s^2 x 0.5 m = 2.45 N m
the lever needs at 90 deg: without a reduction the motor cannot hold the load there, and no
controller can track the 90 deg reference. The plant assumes ``N`` = 40 (an ideal, lossless
gear head), chosen because:

* holding the load at 90 deg then takes 2.45 / 40 = 0.061 N m at the motor (6 % of stall,
  2.37 A, 1.45 V, a 53 % duty cycle of the +-24 V bang-bang drive);
* the no-load output speed is 923.7 rad/s / 40 = 1323 deg/s. The failure thresholds of
  eq. 6.23 budget Delta^2 / 2000 deg s of IAE for a reference step of Delta deg, which is the
  IAE of a ramp at 1000 deg/s: the output must be able to move faster than that. With N = 40 an
  ideal switching controller uses 3.5 of the 5.85 deg s allowed for the first 90 deg step and
  12.6 of the 18 allowed for a 180 deg inversion (N = 50: 4.3 and 15.6; N = 20: 2.1 and 6.5,
  but a 4x stiffer, chattering load; N = 100: 8.0 and 30.9, failing at every step);
* the error-rate membership functions (Table 6.12, up to +-70 units of 10 deg/s, see
  ``gpfrl_core.performance``) then span the speeds the output actually reaches.

The load's inertia is *not* reflected by default: eq. 6.14 has the rotor's J only and the load
enters as a torque. Reflecting it (0.125 kg m^2 / N^2, 23x the rotor at N = 40) is physically
right but makes the dissertation's thresholds unreachable: the best switching controller needs
at least 7.2 deg s of IAE for the first step at any ratio (minimum near N = 50), over the
5.85 allowed. ``reflect_inertia=True`` is there to show it.

The controller of appendix C does not act at every plant step: ``run`` holds one voltage for
``n`` plant steps (a zero-order hold), and :class:`DCMotor` steps ``control_every`` of them
per call (default 10, i.e. 1e-4 s; see the benchmark for the reading of appendix C).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gpfrl_core.jit import kernel

THETA, OMEGA, CURRENT = 0, 1, 2


class DCMotorParams(NamedTuple):
    """Table 6.10 (motor), section 6.3.2 (lever and load) and the assumed gear ratio (SI)."""

    resistance: float = 0.611  # Re, ohm
    ke: float = 0.02587885  # back-emf constant, V/(rad/s)
    inductance: float = 0.00012  # L, H
    kt: float = 0.0259  # torque constant, N m/A
    damping: float = 0.00000432  # D, N m s (viscous, motor side)
    inertia: float = 0.00000333  # J of the rotor, kg m^2
    mass: float = 0.5  # load at the lever's end, kg
    lever: float = 0.5  # lever length d, m (massless)
    gravity: float = 9.8  # m/s^2
    gear_ratio: float = 40.0  # N: motor turns per output turn (assumed, see the module)
    reflect_inertia: bool = False  # add M d^2 / N^2 to the rotor's inertia
    tau: float = 1e-5  # Euler step, s (eq. 6.16-6.18)
    v_max: float = 24.0  # |V| limit, V


@kernel
def load_torque(theta: float, p: DCMotorParams) -> float:
    """Appendix C ``motor_mass``: the load's torque M g d sin(theta) at the output shaft (N m)."""
    return p.mass * p.gravity * p.lever * math.sin(theta)


@kernel
def motor_inertia(p: DCMotorParams) -> float:
    """The inertia the motor accelerates (kg m^2): J, plus M d^2 / N^2 if reflected."""
    if p.reflect_inertia:
        return p.inertia + p.mass * p.lever * p.lever / (p.gear_ratio * p.gear_ratio)
    return p.inertia


@kernel
def derivatives(state: NDArray[np.float64], volt: float, p: DCMotorParams) -> tuple:
    """Eq. 6.13 (di/dt) and eq. 6.14 (output angular acceleration) at ``state`` under ``volt``."""
    n = p.gear_ratio
    omega_m = n * state[OMEGA]
    i = state[CURRENT]
    di = (volt - p.resistance * i - p.ke * omega_m) / p.inductance
    torque = p.kt * i - p.damping * omega_m - load_torque(state[THETA], p) / n
    return di, torque / motor_inertia(p) / n


@kernel
def step(state: NDArray[np.float64], volt: float, p: DCMotorParams) -> None:
    """One Euler step of eq. 6.16-6.18 in place, the voltage first limited to +-v_max."""
    v = min(max(volt, -p.v_max), p.v_max)
    di, acc = derivatives(state, v, p)
    state[THETA] += p.tau * state[OMEGA]
    state[OMEGA] += p.tau * acc
    state[CURRENT] += p.tau * di


@kernel
def run(state: NDArray[np.float64], volt: float, n: int, p: DCMotorParams) -> None:
    """``n`` Euler steps (eq. 6.16-6.18) under one held voltage: the plant between two
    decisions of a controller that acts every ``n`` plant steps."""
    for _ in range(n):
        step(state, volt, p)


@kernel
def no_load_speed(volt: float, p: DCMotorParams) -> float:
    """Steady motor-shaft speed (rad/s) under ``volt`` with no load: V Kt / (Re D + Ke Kt)."""
    return volt * p.kt / (p.resistance * p.damping + p.ke * p.kt)


@kernel
def holding_current(theta: float, p: DCMotorParams) -> float:
    """Current (A) whose torque balances the load at rest at ``theta``: M g d sin / (N Kt)."""
    return load_torque(theta, p) / (p.gear_ratio * p.kt)


class DCMotor:
    """The geared DC motor and lever as a small class: ``reset`` and ``step``, no I/O.

    >>> plant = DCMotor()
    >>> state = plant.reset()        # [theta, omega, current] = 0: lever hanging at rest
    >>> state = plant.step(24.0)     # +24 V for control_every plant steps (1e-4 s)
    """

    def __init__(self, params: DCMotorParams | None = None, control_every: int = 10) -> None:
        self.params = params or DCMotorParams()
        if self.params.tau <= 0.0 or self.params.v_max <= 0.0 or self.params.gear_ratio <= 0.0:
            raise ValueError("tau, v_max and gear_ratio must be > 0")
        if control_every < 1:
            raise ValueError(f"control_every must be >= 1, got {control_every}")
        self.control_every = control_every
        self.state = np.zeros(3)

    @property
    def period(self) -> float:
        """Seconds of plant time per :meth:`step`."""
        return self.control_every * self.params.tau

    def reset(self, state: ArrayLike | None = None) -> NDArray[np.float64]:
        """Start at ``state`` (default 0: the lever hanging, at rest, no current)."""
        start = np.zeros(3) if state is None else np.asarray(state, dtype=np.float64)
        if start.shape != (3,) or not np.all(np.isfinite(start)):
            raise ValueError(f"a DC-motor state is 3 finite numbers, got {start!r}")
        self.state = start.copy()
        return self.state.copy()

    def step(self, volt: float) -> NDArray[np.float64]:
        """Hold ``volt`` (limited to +-v_max) for ``control_every`` plant steps; returns the
        new state."""
        if not math.isfinite(volt):
            raise ValueError(f"voltage must be finite, got {volt}")
        run(self.state, float(volt), self.control_every, self.params)
        return self.state.copy()


def square_reference(segment: int, amplitude: float = math.pi / 2.0) -> float:
    """The section 6.3.2 reference (rad) of reference segment ``segment`` (0, 1, ...):
    +``amplitude`` in the first, then inverted in each next one (90 deg, -90 deg, ...)."""
    return amplitude if segment % 2 == 0 else -amplitude
