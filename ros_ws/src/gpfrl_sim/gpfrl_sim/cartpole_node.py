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

from sensor_msgs.msg import JointState
from std_msgs.msg import UInt32

from gpfrl_sim._node_util import declare, run
from gpfrl_sim.plant_node import STATE_QOS, PlantNode
from gpfrl_sim.plants.cartpole import CartPole, CartPoleParams


class CartPoleNode(PlantNode):
    command_topic = "cartpole/force"
    command_unit = "N"

    def __init__(self) -> None:
        super().__init__("cartpole_sim")
        defaults = CartPoleParams()
        tau = declare(self, "tau", defaults.tau, "Euler step (s)", minimum=0.0, strict_min=True)
        force_max = declare(self, "force_max", defaults.force_max, "force limit (N)",
                            minimum=0.0, strict_min=True)  # fmt: skip
        self.spread = declare(self, "reset_spread", 0.0, "uniform random offset +-this on every "
                              "state component at each reset (0: start at rest, upright)",
                              minimum=0.0)  # fmt: skip
        seed = declare(self, "seed", 0, "seed of the reset offsets")
        self.plant = CartPole(defaults._replace(tau=tau, force_max=force_max), seed=seed)
        self.period = tau
        self.plant.reset(spread=self.spread)
        self.failures = 0
        self.applied = 0.0
        self.state_pub = self.create_publisher(JointState, "cartpole/state", STATE_QOS)
        self.failures_pub = self.create_publisher(UInt32, "cartpole/failures", STATE_QOS)
        self.start()

    def limit(self, value: float) -> float:
        f = self.plant.params.force_max
        return min(max(value, -f), f)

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
    return run(CartPoleNode, "cartpole_sim", args)


if __name__ == "__main__":
    raise SystemExit(main())
