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

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from gpfrl_sim._node_util import declare, run
from gpfrl_sim.plant_node import STATE_QOS, PlantNode
from gpfrl_sim.plants import dc_motor
from gpfrl_sim.plants.dc_motor import DCMotor, DCMotorParams


class DCMotorNode(PlantNode):
    command_topic = "dc_motor/voltage"
    command_unit = "V"

    def __init__(self) -> None:
        super().__init__("dc_motor_sim")
        defaults = DCMotorParams()
        every = declare(self, "control_every", 10, "plant Euler steps (of tau) per step, one "
                        "voltage held over them", minimum=1)  # fmt: skip
        tau = declare(self, "tau", defaults.tau, "Euler step (s)", minimum=0.0, strict_min=True)
        gear = declare(self, "gear_ratio", defaults.gear_ratio, "motor turns per output turn",
                       minimum=0.0, strict_min=True)  # fmt: skip
        v_max = declare(self, "v_max", defaults.v_max, "voltage limit (V)", minimum=0.0,
                        strict_min=True)  # fmt: skip
        self.amplitude = declare(self, "reference_amplitude", math.pi / 2.0, "reference level "
                                 "(rad), inverted every reference_period")  # fmt: skip
        self.ref_period = declare(self, "reference_period", 1.5, "seconds between inversions of "
                                  "the reference", minimum=0.0, strict_min=True)  # fmt: skip
        params = defaults._replace(tau=tau, gear_ratio=gear, v_max=v_max)
        self.plant = DCMotor(params, control_every=every)
        self.plant.reset()
        self.period = self.plant.period
        self.state_pub = self.create_publisher(JointState, "dc_motor/state", STATE_QOS)
        self.ref_pub = self.create_publisher(Float64, "dc_motor/reference", STATE_QOS)
        self.start()

    def limit(self, value: float) -> float:
        v = self.plant.params.v_max
        return min(max(value, -v), v)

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
    return run(DCMotorNode, "dc_motor_sim", args)


if __name__ == "__main__":
    raise SystemExit(main())
