"""A tiny node for the infrastructure tests: publish the given payloads once, spin until SIGINT.

    python tests/nodes/talker.py TOPIC PAYLOAD...

The publisher is reliable and transient-local with room for every payload, so a subscriber that
joins later still receives all of them, in order. Exits 0 on SIGINT.
"""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from std_msgs.msg import String


def main() -> int:
    topic, *payloads = remove_ros_args(sys.argv)[1:]
    rclpy.init()
    node = Node("talker")
    qos = QoSProfile(
        depth=max(1, len(payloads)),
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    publisher = node.create_publisher(String, topic, qos)
    for payload in payloads:
        publisher.publish(String(data=payload))
    print(f"talker: published {len(payloads)} messages on {publisher.topic_name}", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print("talker: stopped cleanly", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
