"""A graph of :mod:`gpfrl_bringup.graphs` as a launch description (imported by the launch files
on a ROS 2 install: ``launch`` and ``launch_ros`` are not on PyPI)."""

from __future__ import annotations

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitution import Substitution
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare

from gpfrl_bringup.graphs import Graph, NodeSpec, Ref, Value, launch_text, parts


def substitutions(text: str) -> list[str | Substitution]:
    """A graph string: its literal pieces as text, its ``{argument}`` as LaunchConfiguration."""
    pieces = [LaunchConfiguration(p.name) if isinstance(p, Ref) else p for p in parts(text)]
    return pieces or [""]


def parameter(graph: Graph, value: Value) -> Value | ParameterValue:
    """A node parameter: a constant as it is; ``"{name}"`` alone the argument's value with the
    argument's type (so that "" stays a string and "true" a bool, whatever YAML would make of
    them); other text with arguments in it, a string."""
    pieces = parts(value) if isinstance(value, str) else []
    if not any(isinstance(p, Ref) for p in pieces):
        return value
    kind = graph.argument(pieces[0].name).type if len(pieces) == 1 else str
    return ParameterValue([LaunchConfiguration(p.name) if isinstance(p, Ref) else p
                           for p in pieces], value_type=kind)  # fmt: skip


def node(graph: Graph, spec: NodeSpec) -> Node:
    """``spec`` as a launch_ros Node: its parameter file
    (``share/<package>/config/<param_file>.yaml``) first, then the graph's parameters."""
    param_file = [FindPackageShare(spec.package), "/config/", *substitutions(spec.param_file),
                  ".yaml"]  # fmt: skip
    return Node(
        package=spec.package,
        executable=substitutions(spec.executable),
        name=substitutions(spec.name),
        output="screen",
        parameters=[param_file, {k: parameter(graph, v) for k, v in spec.parameters.items()}],
        remappings=[(substitutions(a), substitutions(b)) for a, b in spec.remappings],
        condition=IfCondition(LaunchConfiguration(spec.when)) if spec.when else None,
    )


def launch_description(graph: Graph) -> LaunchDescription:
    """Every argument of ``graph`` declared, then its nodes in order."""
    arguments = [
        DeclareLaunchArgument(a.name, default_value=substitutions(launch_text(a.default)),
                              description=a.description, choices=list(a.choices) or None)
        for a in graph.arguments
    ]  # fmt: skip
    return LaunchDescription([*arguments, *(node(graph, n) for n in graph.nodes)])
