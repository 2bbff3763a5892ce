"""What the launch files share (imported by them on a ROS 2 install: ``launch`` and
``launch_ros`` are not on PyPI)."""

from __future__ import annotations

from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def config(package: str, name: str) -> PathJoinSubstitution:
    """The installed parameter file ``share/<package>/config/<name>.yaml``."""
    return PathJoinSubstitution([FindPackageShare(package), "config", f"{name}.yaml"])


def arg(name: str, value_type: type) -> ParameterValue:
    """Launch argument ``name`` as a parameter value of ``value_type`` (so that "" stays a
    string and "true" a bool, whatever YAML would make of them)."""
    return ParameterValue(LaunchConfiguration(name), value_type=value_type)
