"""tools/ros2run, the pip-path stand-in for `ros2 run`; tools/fix-ros-cmake.py, which lets the
interface package build against the ROS wheels."""

import importlib.util
import subprocess
import sysconfig
from pathlib import Path

import numpy

TOOLS = Path(__file__).resolve().parents[1] / "tools"
ROS2RUN = TOOLS / "ros2run"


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


def test_fix_ros_cmake_points_the_wheels_exports_at_this_interpreter(tmp_path):
    spec = importlib.util.spec_from_file_location("fix_ros_cmake", TOOLS / "fix-ros-cmake.py")
    assert spec is not None and spec.loader is not None
    fix_ros_cmake = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fix_ros_cmake)
    export = tmp_path / "share" / "std_msgs" / "cmake" / "export_py.cmake"
    export.parent.mkdir(parents=True)
    export.write_text(
        'INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;'
        '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"\n'
    )
    untouched = tmp_path / "share" / "std_msgs" / "cmake" / "other.cmake"
    untouched.write_text("set(X 1)\n")
    assert fix_ros_cmake.fix(tmp_path) == [export]
    text = export.read_text()
    assert "/opt/python" not in text
    assert f"{sysconfig.get_paths()['include']};{numpy.get_include()}" in text
    assert fix_ros_cmake.fix(tmp_path) == []  # a second run changes nothing
    assert untouched.read_text() == "set(X 1)\n"
