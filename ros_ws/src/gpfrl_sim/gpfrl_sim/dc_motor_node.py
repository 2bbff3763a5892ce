"""``dc_motor_sim``: the geared DC motor and lever (:class:`gpfrl_sim.plants.dc_motor.DCMotor`)
on topics, under the reference schedule of section 6.3.2 (``gpfrl_core.performance``'s, the
benchmark's: docs/gpfrl.md, "DC motor").

Publishes ``dc_motor/state`` (``sensor_msgs/JointState``): joint ``shaft`` with the output
shaft's angle (rad, 0 hanging down, positive towards the horizontal), its speed (rad/s) and the
armature current (A) as effort; and ``dc_motor/reference`` (``std_msgs/Float64``, rad): the
reference of the state, published just before it. Subscribes to ``dc_motor/voltage``
(``std_msgs/Float64``, V, limited to +-v_max) and ``dc_motor/reset`` (``std_msgs/Empty``).

The reference holds +-``reference_amplitude`` for ``reference_period`` s per segment, inverted
from one segment to the next (+90 deg, -90 deg, ...); a reset (what the learner sends instead
of a voltage after a failure) puts the lever back at rest at 0 and restarts the current segment,
and publishes the new start state (in lock-step the next step waits for a voltage again).

A step is ``control_every`` Euler steps of ``tau`` under one held voltage (1e-4 s by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sensor_msgs.msg import JointState
from std_msgs.msg import Empty, Float64

from gpfrl_ros import ParameterError, param, run
from gpfrl_sim.plant_node import COMMAND_QOS, PlantNode, PlantSettings
from gpfrl_sim.plants import dc_motor
from gpfrl_sim.plants.dc_motor import DCMotor, DCMotorParams

_DEFAULTS = DCMotorParams()


@dataclass(frozen=True)
class DCMotorSettings(PlantSettings):
    control_every: int = param(10, "plant Euler steps (of tau) per step, one voltage held over "
                               "them", minimum=1)  # fmt: skip
    tau: float = param(_DEFAULTS.tau, "Euler step (s)", above=0.0)
    gear_ratio: float = param(_DEFAULTS.gear_ratio, "motor turns per output turn", above=0.0)
    v_max: float = param(_DEFAULTS.v_max, "voltage limit (V)", above=0.0)
    reference_amplitude: float = param(math.pi / 2.0, "reference level (rad), inverted from "
                                       "one segment to the next")  # fmt: skip
    reference_period: float = param(1.5, "seconds per reference segment (a whole number of "
                                    "steps)", above=0.0)  # fmt: skip
    start_subscribers: int = param(0, "lockstep: publish the initial state (which starts the "
                                   "run) once dc_motor/state and dc_motor/reference have this "
                                   "many subscribers (the learner, a recorder); 0: at once",
                                   minimum=0)  # fmt: skip


class DCMotorNode(PlantNode):
    command_topic = "dc_motor/voltage"
    command_unit = "V"

    def __init__(self) -> None:
        super().__init__("dc_motor_sim", DCMotorSettings)
        s = self.settings
        self.amplitude = s.reference_amplitude
        params = _DEFAULTS._replace(tau=s.tau, gear_ratio=s.gear_ratio, v_max=s.v_max)
        self.plant = DCMotor(params, control_every=s.control_every)
        self.plant.reset()
        self.period = self.plant.period
        self.command_max = self.plant.params.v_max
        #: steps per reference segment; the segment and the steps into it
        self.segment_steps = round(s.reference_period / self.period)
        if self.segment_steps < 1 or abs(self.segment_steps * self.period - s.reference_period) \
                > 1e-9 * s.reference_period:  # fmt: skip
            raise ParameterError(f"parameter 'reference_period': {s.reference_period} is not a "
                                 f"whole number of steps of {self.period:g} s")  # fmt: skip
        self.segment = 0
        self.into_segment = 0
        self.resets = 0
        self.state_pub = self.create_publisher(JointState, "dc_motor/state", self.state_qos)
        self.ref_pub = self.create_publisher(Float64, "dc_motor/reference", self.state_qos)
        self.start_publishers = (self.state_pub, self.ref_pub)
        self.start_subscribers = s.start_subscribers
        self.create_subscription(Empty, "dc_motor/reset", self._on_reset, COMMAND_QOS)
        self.start()

    def plant_step(self, command: float, n: int) -> None:
        p = self.plant
        dc_motor.run(p.state, float(command), n * p.control_every, p.params)
        self.steps += n
        self.into_segment += n
        self.segment += self.into_segment // self.segment_steps
        self.into_segment %= self.segment_steps
        self.publish_state()

    def _on_reset(self, _: Empty) -> None:
        """Back at rest at 0, the current segment from its start; publish the start state."""
        self.plant.reset()
        self.command = 0.0
        self.into_segment = 0
        self.resets += 1
        self.publish_state()

    def publish_state(self) -> None:
        theta, omega, current = (float(v) for v in self.plant.state)
        ref = dc_motor.square_reference(self.segment, self.amplitude)
        self.ref_pub.publish(Float64(data=ref))
        msg = JointState()
        msg.header.stamp = self.stamp()
        msg.name = ["shaft"]
        msg.position = [theta]
        msg.velocity = [omega]
        msg.effort = [current]
        self.state_pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    return run("dc_motor_sim", DCMotorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
