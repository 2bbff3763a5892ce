"""What every node of the project shares: parameters declared from one frozen dataclass and
validated without ROS (:mod:`gpfrl_ros.parameters`), and one ``main`` (:mod:`gpfrl_ros.main`)."""

from gpfrl_ros.main import STOP_SIGNALS, run, spin_until
from gpfrl_ros.parameters import ParameterError, declare, param, specs, validate

__all__ = ["STOP_SIGNALS", "ParameterError", "declare", "param", "run", "specs", "spin_until",
           "validate"]
