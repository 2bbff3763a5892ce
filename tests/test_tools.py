"""tools/ros2run, the pip-path stand-in for `ros2 run`."""

import subprocess
from pathlib import Path

ROS2RUN = Path(__file__).resolve().parents[1] / "tools" / "ros2run"


def _ros2run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(ROS2RUN), *args], capture_output=True, text=True, timeout=60)


def test_missing_executable_lists_the_available_ones():
    result = _ros2run("gpfrl_core", "no_such_node")
    assert result.returncode == 2
    assert "no executable 'no_such_node' in package 'gpfrl_core'" in result.stderr
    assert "available:" in result.stderr


def test_unknown_package_lists_the_built_ones():
    result = _ros2run("no_such_package", "node")
    assert result.returncode == 2
    assert "package 'no_such_package' is not in ros_ws/install" in result.stderr
    for package in ("gpfrl_core", "khepera_driver", "gpfrl_sim", "gpfrl_bringup"):
        assert package in result.stderr
