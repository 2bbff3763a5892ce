"""``gpfrl/KheperaIR-v0``: the simulated Khepera III (:mod:`gpfrl_sim.khepera`) with its ring of
IR sensors as the observation, one control period of the ``make demo`` graph per step.

One step is what the graph does in one driver cycle (``gpfrl_bringup.in_process``, the graph in
one process): the wheel speeds (m/s) are scaled by one factor so that neither exceeds
``max_wheel_speed`` (:func:`khepera3.robot.limit_wheels`, as the driver scales them) and go to
the robot as whole firmware units (:func:`khepera3.robot.speed_to_units`, the ``D`` command the
driver sends), then the simulator advances one control period, :data:`CONTROL_PERIOD` s in
integration steps of :data:`SIM_STEP` s (``khepera_sim``'s ``step_on_request``: each ``N``
advances one period, then senses), and reports the 11 readings (``N``) and the wheel speeds in
firmware units (``E``). The observation is the 9 ring readings normalised as the driver
normalises them for ``ir/proximity`` (:func:`khepera3.robot.ir_proximity` with
:data:`khepera3.robot.IR_FULL_SCALE`, float32), and with ``wheel_speeds`` the measured wheel
speeds (``E`` in m/s, :func:`khepera3.robot.units_to_speed`).

Reward of a step (SI): ``progress`` x v - ``collision`` x c, where v (m/s) is the measured
forward speed (the mean of the two measured wheel speeds: a robot stalled against an obstacle
earns nothing, one sliding along it earns its slide) and c the contacts the step began
(:attr:`~gpfrl_sim.khepera.robot_sim.KheperaSim.collisions`: a contact that lasts counts
once). Defaults 1 per m/s and 1 per contact: driving at the top speed (0.333 m/s) for one
period earns 0.33. The episode never terminates (obstacle avoidance has no failure); it is
truncated after ``max_steps`` steps (1200: one simulated minute).

Seeding: ``reset(seed=s)`` gives the simulator's sensor noise the generator
``default_rng(s)``, as ``KheperaSim(world, seed=s)`` and the demo's graph for seed ``s`` have it
(an episode from the world's start with the graph's commands reads what the graph reads), and
the random start poses :func:`gpfrl_sim.khepera.worldgen.start_generator` (s), as
``benchmarks.khepera_learning`` draws run ``s``'s start. A ``reset()`` without a seed goes on
with both generators; the first reset without any seed draws one from the environment's
``np_random``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from gpfrl_gym import options as opt
from gpfrl_sim.khepera import worldgen
from gpfrl_sim.khepera.robot_sim import KheperaSim, KheperaSimParams
from gpfrl_sim.khepera.world import World, WorldError
from khepera3.robot import (
    IR_FULL_SCALE,
    RING,
    TOP_WHEEL_SPEED,
    ir_proximity,
    limit_wheels,
    speed_factor_for_firmware,
    speed_to_units,
    units_to_speed,
)

#: What reset and step return.
Reset = tuple[NDArray[np.float32], dict[str, Any]]
Step = tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]
ENV_ID = "gpfrl/KheperaIR-v0"
#: s each step advances (the graph's ``control_period``: 20 cycles a second).
CONTROL_PERIOD = 0.05
#: s per integration step of the simulator (the graph's ``sim_step``).
SIM_STEP = 0.02
#: The simulated robot's firmware major version (the graph's): it sets the speed units.
FIRMWARE_VERSION = 2
#: Firmware speed units per m/s of that firmware (144.01 per mm/s).
UNITS_PER_M_S = speed_factor_for_firmware(FIRMWARE_VERSION)
N_RING = len(RING)


def resolve_world(spec: str | Path | World) -> World:
    """The world of option ``world``: a World, a shipped world's name (``arena``), a YAML path,
    or a generated world ``character:seed`` (``cluttered:3``, :func:`worldgen.from_spec`).
    :class:`~gpfrl_gym.options.OptionError` naming the option when there is none such."""
    if isinstance(spec, World):
        return spec
    if not isinstance(spec, str | Path):
        raise opt.refuse(ENV_ID, "world", f"must be a world name, a path or 'character:seed', "
                         f"got {spec!r}")  # fmt: skip
    try:
        return worldgen.from_spec(str(spec))
    except WorldError as error:
        raise opt.refuse(ENV_ID, "world", str(error)) from None


class KheperaIREnv(gymnasium.Env[NDArray[np.float32], NDArray[np.float32]]):
    """The Khepera III in a world, seen through its IR ring (the module docstring).

    >>> env = gymnasium.make("gpfrl/KheperaIR-v0", world="cluttered:3", random_start=True)
    >>> obs, info = env.reset(seed=0)        # 9 readings in [0, 1]
    >>> obs, r, terminated, truncated, info = env.step(np.array([0.1, 0.1], np.float32))

    Observation: Box(0, 1, (9,), float32), the ring readings in the driver's order
    (``khepera3.robot.IR_NAMES``: back_left, left_90, left_45, front_left, front_right, right_45,
    right_90, back_right, back); with ``wheel_speeds`` Box((11,)) with the measured wheel speeds
    [left, right] (m/s, within +-``max_wheel_speed``) after them. Action: Box(-max_wheel_speed,
    max_wheel_speed, (2,), float32), the wheel speeds [left, right] in m/s.
    """

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's class attribute)

    def __init__(self, world: str | Path | World = "arena", random_start: bool = False,
                 max_steps: int = 1200, wheel_speeds: bool = False,
                 max_wheel_speed: float = TOP_WHEEL_SPEED, progress: float = 1.0,
                 collision: float = 1.0, render_mode: str | None = None) -> None:  # fmt: skip
        opt.no_render(ENV_ID, render_mode)
        self.random_start = opt.flag(ENV_ID, "random_start", random_start)
        self.max_steps = opt.integer(ENV_ID, "max_steps", max_steps, 1)
        self.wheel_speeds = opt.flag(ENV_ID, "wheel_speeds", wheel_speeds)
        self.max_wheel_speed = opt.number(ENV_ID, "max_wheel_speed", max_wheel_speed, above=0.0,
                                          maximum=TOP_WHEEL_SPEED)  # fmt: skip
        self.progress = opt.number(ENV_ID, "progress", progress)
        self.collision = opt.number(ENV_ID, "collision", collision)
        self.world = resolve_world(world)
        try:
            self.sim = KheperaSim(self.world, KheperaSimParams(firmware_version=FIRMWARE_VERSION))
        except ValueError as error:  # the world's start overlaps an obstacle
            raise opt.refuse(ENV_ID, "world", str(error)) from None
        self.render_mode = render_mode
        limit = np.float32(self.max_wheel_speed)
        self.action_space = spaces.Box(-limit, limit, (2,), np.float32)
        low = np.zeros(N_RING + 2 * self.wheel_speeds, dtype=np.float32)
        high = np.ones_like(low)
        low[N_RING:], high[N_RING:] = -limit, limit
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self._space: worldgen.FreeSpace | None = None  # the start's free space, when needed
        self._noise: np.random.Generator | None = None
        self._starts: np.random.Generator | None = None
        self._steps: int | None = None  # None: reset() first
        self._distance = 0.0

    # --- the graph's cycle ---------------------------------------------------------------

    def _cycle(self) -> tuple[NDArray[np.float32], NDArray[np.float64]]:
        """One ``N`` (advance one control period, then sense) and ``E``: the observation and
        the measured wheel speeds [left, right] (m/s)."""
        sim = self.sim
        sim.advance(CONTROL_PERIOD, SIM_STEP)
        proximity = ir_proximity(sim.sense(), IR_FULL_SCALE)[:N_RING]
        measured = np.array([units_to_speed(u, UNITS_PER_M_S) for u in sim.wheel_speeds()])
        if not self.wheel_speeds:
            return proximity, measured
        limit = float(self.observation_space.high[-1])
        speeds = np.clip(measured, -limit, limit).astype(np.float32)
        return np.concatenate([proximity, speeds]), measured

    def _info(self, new_collisions: int, command: tuple[float, float],
              measured: NDArray[np.float64]) -> dict[str, Any]:  # fmt: skip
        sim = self.sim
        return {
            "time": sim.time,  # s of simulated time
            "pose": sim.pose.copy(),  # x, y (m), yaw (rad)
            "collisions": sim.collisions,  # contacts begun since the reset
            "new_collisions": new_collisions,  # ... in this step
            "in_contact": sim.in_contact,
            "distance": self._distance,  # m travelled since the reset
            "command": np.array(command),  # m/s sent to the wheels (whole firmware units)
            "measured": measured,  # m/s the wheels report (E)
        }

    # --- gymnasium -----------------------------------------------------------------------

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> Reset:  # fmt: skip
        """A new episode at the world's start (or a random start, or ``options["start"]``, a
        pose (x, y m, yaw rad)), at rest; the first observation is the graph's first: one
        control period at rest, then the readings."""
        super().reset(seed=seed)
        chosen = opt.reset_options(ENV_ID, options, ("start",))
        if seed is None and self._noise is None:
            seed = int(self.np_random.integers(2**62))
        if seed is not None:
            self._noise = np.random.default_rng(seed)
            self._starts = worldgen.start_generator(seed)
        assert self._noise is not None and self._starts is not None
        self.sim.rng = self._noise
        if "start" in chosen:
            pose = self._start_option(chosen["start"])
        elif self.random_start:
            if self._space is None:
                self._space = worldgen.free_space(self.world)
            pose = worldgen.random_start(self.world, self._starts, space=self._space)
        else:
            pose = self.world.start
        try:
            self.sim.reset(pose)
        except ValueError as error:
            raise opt.OptionError(f"{ENV_ID}: reset option 'start': {error}") from None
        self._steps = 0
        self._distance = 0.0
        obs, measured = self._cycle()
        return obs, self._info(0, (0.0, 0.0), measured)

    def _start_option(self, start: Any) -> tuple[float, float, float]:
        try:
            pose = tuple(float(v) for v in start)
        except (TypeError, ValueError):
            pose = ()
        if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
            raise opt.OptionError(f"{ENV_ID}: reset option 'start': a pose is 3 finite numbers "
                                  f"(x, y m, yaw rad), got {start!r}")  # fmt: skip
        return pose  # type: ignore[return-value]

    def step(self, action: NDArray[np.float32]) -> Step:
        """One control period under the wheel speeds ``action`` [left, right] (m/s)."""
        if self._steps is None:
            raise RuntimeError(f"{ENV_ID}: call reset() before step()")
        a = opt.action(ENV_ID, action, 2, "wheel speeds (m/s)")
        left, right = limit_wheels(float(a[0]), float(a[1]), self.max_wheel_speed)
        units = speed_to_units(left, UNITS_PER_M_S), speed_to_units(right, UNITS_PER_M_S)
        sim = self.sim
        sim.set_speeds(*units)
        before, x0, y0 = sim.collisions, float(sim.pose[0]), float(sim.pose[1])
        obs, measured = self._cycle()
        new = sim.collisions - before
        self._distance += math.hypot(float(sim.pose[0]) - x0, float(sim.pose[1]) - y0)
        reward = self.progress * 0.5 * (measured[0] + measured[1]) - self.collision * new
        self._steps += 1
        truncated = self._steps >= self.max_steps
        command = (units_to_speed(units[0], UNITS_PER_M_S), units_to_speed(units[1], UNITS_PER_M_S))
        return obs, float(reward), False, truncated, self._info(new, command, measured)


__all__ = ["CONTROL_PERIOD", "ENV_ID", "SIM_STEP", "KheperaIREnv", "resolve_world"]
