"""``dc_motor_sim``: the geared DC motor and lever (:class:`gpfrl_sim.plants.dc_motor.DCMotor`)
on topics.

Publishes ``dc_motor/state`` (``sensor_msgs/JointState``): joint ``shaft`` with the output
shaft's angle (rad, 0 hanging down, positive towards the horizontal), its speed (rad/s) and the
armature current (A) as effort; and ``dc_motor/reference`` (``std_msgs/Float64``, rad): the
square-wave reference at the state's time, published just before each state. Subscribes to
``dc_motor/voltage`` (``std_msgs/Float64``, V, limited to +-v_max).

A step is ``control_every`` Euler steps of ``tau`` under one held voltage (1e-4 s by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from gpfrl_ros import param, run
from gpfrl_sim.plant_node import STATE_QOS, PlantNode, PlantSettings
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
    reference_amplitude: float = param(math.pi / 2.0, "reference level (rad), inverted every "
                                       "reference_period")  # fmt: skip
    reference_period: float = param(1.5, "seconds between inversions of the reference",
                                    above=0.0)  # fmt: skip


class DCMotorNode(PlantNode):
    command_topic = "dc_motor/voltage"
    command_unit = "V"

    def __init__(self) -> None:
        super().__init__("dc_motor_sim", DCMotorSettings)
        s = self.settings
        self.amplitude = s.reference_amplitude
        self.ref_period = s.reference_period
        params = _DEFAULTS._replace(tau=s.tau, gear_ratio=s.gear_ratio, v_max=s.v_max)
        self.plant = DCMotor(params, control_every=s.control_every)
        self.plant.reset()
        self.period = self.plant.period
        self.command_max = self.plant.params.v_max
        self.state_pub = self.create_publisher(JointState, "dc_motor/state", STATE_QOS)
        self.ref_pub = self.create_publisher(Float64, "dc_motor/reference", STATE_QOS)
        self.start()

    def plant_step(self, command: float, n: int) -> None:
        p = self.plant
        dc_motor.run(p.state, float(command), n * p.control_every, p.params)
        self.steps += n
        self.publish_state()

    def publish_state(self) -> None:
        theta, omega, current = (float(v) for v in self.plant.state)
        ref = dc_motor.square_reference(self.sim_time, self.amplitude, self.ref_period)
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
