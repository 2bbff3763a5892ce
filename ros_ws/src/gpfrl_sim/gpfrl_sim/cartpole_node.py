"""``cartpole_sim``: the cart-pole plant (:class:`gpfrl_sim.plants.cartpole.CartPole`) on topics.

Publishes ``cartpole/state`` (``sensor_msgs/JointState``): joint ``cart`` with position x (m,
along +x) and velocity (m/s), effort the force applied (N); joint ``pole`` with the angle from
upright (rad, positive leaning towards +x, i.e. a rotation about +y) and its rate (rad/s).
Subscribes to ``cartpole/force`` (``std_msgs/Float64``, N along +x, limited to +-force_max).

On failure (|theta| >= 12 deg or |x| >= 2.4 m) it publishes the failing state, then the
running count of failures on ``cartpole/failures`` (``std_msgs/UInt32``), logs it, resets the
plant and publishes the new start state (same stamp): a failing step gives two state messages.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sensor_msgs.msg import JointState
from std_msgs.msg import UInt32

from gpfrl_ros import param, run
from gpfrl_sim.plant_node import STATE_QOS, PlantNode, PlantSettings
from gpfrl_sim.plants.cartpole import CartPole, CartPoleParams

_DEFAULTS = CartPoleParams()


@dataclass(frozen=True)
class CartPoleSettings(PlantSettings):
    tau: float = param(_DEFAULTS.tau, "Euler step (s)", above=0.0)
    force_max: float = param(_DEFAULTS.force_max, "force limit (N)", above=0.0)
    reset_spread: float = param(0.0, "uniform random offset +-this on every state component "
                                "at each reset (0: start at rest, upright)",
                                minimum=0.0)  # fmt: skip
    seed: int = param(0, "seed of the reset offsets", minimum=0)


class CartPoleNode(PlantNode):
    command_topic = "cartpole/force"
    command_unit = "N"

    def __init__(self) -> None:
        super().__init__("cartpole_sim", CartPoleSettings)
        s = self.settings
        tau = s.tau
        self.spread = s.reset_spread
        self.plant = CartPole(_DEFAULTS._replace(tau=tau, force_max=s.force_max), seed=s.seed)
        self.period = tau
        self.command_max = self.plant.params.force_max
        self.plant.reset(spread=self.spread)
        self.failures = 0
        self.applied = 0.0
        self.state_pub = self.create_publisher(JointState, "cartpole/state", STATE_QOS)
        self.failures_pub = self.create_publisher(UInt32, "cartpole/failures", STATE_QOS)
        self.start()

    def plant_step(self, command: float, n: int) -> None:
        self.applied = command
        for _ in range(n):
            state, failed = self.plant.step(command)
            self.steps += 1
            if failed:
                self.publish_state()
                self.failures += 1
                self.failures_pub.publish(UInt32(data=self.failures))
                self.get_logger().info(
                    f"failure {self.failures} at t = {self.sim_time:.2f} s: x = {state[0]:.3f} m, "
                    f"theta = {math.degrees(state[2]):.2f} deg; reset"
                )
                self.plant.reset(spread=self.spread)
                self.applied = 0.0
        self.publish_state()

    def publish_state(self) -> None:
        x, x_dot, theta, theta_dot = (float(v) for v in self.plant.state)
        msg = JointState()
        msg.header.stamp = self.stamp()
        msg.name = ["cart", "pole"]
        msg.position = [x, theta]
        msg.velocity = [x_dot, theta_dot]
        msg.effort = [float(self.applied), 0.0]
        self.state_pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    return run("cartpole_sim", CartPoleNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
