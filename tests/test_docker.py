"""docker/: the image and the compose file, checked statically (no container engine runs
here): hadolint, the compose services, PyPI pins, and apt packages for every exec_depend."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import yaml
from catkin_pkg.package import parse_package

REPO = Path(__file__).resolve().parents[1]
DOCKER = REPO / "docker"
PACKAGES = ["khepera3", "khepera_msgs", "gpfrl_core", "khepera_driver", "gpfrl_sim",
            "gpfrl_bringup", "gpfrl_gym"]  # fmt: skip
BASE = "ros:jazzy-ros-base"

# rosdep key -> the apt package (Ubuntu 24.04, ROS 2 Jazzy) that provides it; None: in the
# base image (ros-base: ros_core, rclpy, the core interfaces, ament_cmake and the rosidl
# generators that build the interface package, cmake and a compiler).
APT_OF_KEY: dict[str, str | None] = {
    "python3-numpy": "python3-numpy",
    "python3-yaml": "python3-yaml",
    "python3-serial": "python3-serial",
    "python3-matplotlib": "python3-matplotlib",
    "python3-mcap-pip": "mcap",  # from PyPI, pinned
    "python3-gymnasium-pip": "gymnasium",  # from PyPI, pinned (package gpfrl_gym only)
    "python3-foxglove-sdk-pip": "foxglove-sdk",  # from PyPI, pinned (the live view)
    "rclpy": None,
    "rcl_interfaces": None,
    "ament_index_python": None,
    "std_msgs": None,
    "builtin_interfaces": None,
    "rosgraph_msgs": None,
    "ament_cmake": None,
    "rosidl_default_generators": None,
    "rosidl_default_runtime": None,
    "launch": None,
    "launch_ros": "ros-jazzy-launch-ros",  # in ros-base already; named, so it stays
    "sensor_msgs": "ros-jazzy-sensor-msgs",
    "geometry_msgs": "ros-jazzy-geometry-msgs",
    "diagnostic_msgs": "ros-jazzy-diagnostic-msgs",
    "nav_msgs": "ros-jazzy-nav-msgs",
    "visualization_msgs": "ros-jazzy-visualization-msgs",
    # the standard package on a ROS install; ros_ws/pip_only/tf2_msgs stands in on the pip path
    "tf2_msgs": "ros-jazzy-tf2-msgs",
    "gpfrl_core": "workspace",
    "gpfrl_ros": "workspace",
    "khepera3": "workspace",
    "khepera_driver": "workspace",
    "khepera_msgs": "workspace",
    "gpfrl_sim": "workspace",
    "gpfrl_bringup": "workspace",
    "gpfrl_gym": "workspace",
}


def _instructions() -> list[tuple[str, str]]:
    """The Dockerfile's instructions (continuation lines joined, comments dropped)."""
    text = (DOCKER / "Dockerfile").read_text()
    lines = [line for line in text.splitlines() if not line.lstrip().startswith("#")]
    joined = re.sub(r"\\\n", " ", "\n".join(lines))
    return [tuple(line.split(None, 1)) for line in joined.splitlines() if line.strip()]


def _run_commands() -> list[list[str]]:
    """Each `&&`-separated command of every RUN, as words."""
    out = []
    for op, arg in _instructions():
        if op == "RUN":
            out += [shlex.split(part) for part in arg.split("&&")]
    return out


def _installed(tool: str, subcommand: str) -> list[str]:
    words: list[str] = []
    for cmd in _run_commands():
        if cmd[:2] == [tool, subcommand]:
            words += [w for w in cmd[2:] if not w.startswith("-")]
    return words


def _pins(path: Path) -> dict[str, str]:
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, version = line.split("==")
            pins[name.lower().replace("_", "-")] = version
    return pins


def test_hadolint_passes() -> None:
    hadolint = Path(sys.executable).parent / "hadolint"
    out = subprocess.run([str(hadolint), str(DOCKER / "Dockerfile")],
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    # every ignore is explained by the comment lines above it
    lines = (DOCKER / "Dockerfile").read_text().splitlines()
    for i, line in enumerate(lines):
        if "hadolint ignore" in line:
            comment = " ".join(lines[max(0, i - 3) : i])
            assert lines[i - 1].startswith("#") and "pin" in comment, line


def test_the_image_builds_the_workspace_on_ros_jazzy() -> None:
    ops = _instructions()
    assert ops[0] == ("FROM", BASE)
    assert ("COPY", "ros_ws/src src") in ops
    assert any(cmd[:2] == ["colcon", "build"] for cmd in _run_commands())
    assert ("ENTRYPOINT", '["/entrypoint.sh"]') in ops
    entry = (DOCKER / "entrypoint.sh").read_text()
    assert entry.startswith("#!/bin/bash")
    sourced = re.findall(r"^source (\S+)", entry, re.M)
    assert sourced == ["/opt/ros/jazzy/setup.bash", "/ws/install/setup.bash"]
    assert entry.rstrip().endswith('exec "$@"')
    assert (DOCKER / "entrypoint.sh").stat().st_mode & 0o111, "entrypoint.sh is not executable"


def test_every_pypi_package_is_pinned_as_in_requirements() -> None:
    wanted = {**_pins(REPO / "constraints.txt"), **_pins(REPO / "requirements.txt")}
    pip = _installed("pip", "install")
    assert pip, "the image installs mcap from PyPI"
    for spec in pip:
        name, sep, version = spec.partition("==")
        assert sep, f"{spec} is not pinned"
        assert wanted[name.lower()] == version, f"{spec}: requirements pin {wanted[name.lower()]}"
    pip_runs = [c for c in _run_commands() if c[:2] == ["pip", "install"]]
    assert all("--break-system-packages" in c for c in pip_runs)  # Ubuntu 24.04's PEP 668


def test_every_exec_and_buildtool_depend_is_installed_or_in_the_base_image() -> None:
    apt = set(_installed("apt-get", "install"))
    pip = {spec.partition("==")[0] for spec in _installed("pip", "install")}
    for package in PACKAGES:
        manifest = parse_package(REPO / "ros_ws" / "src" / package)
        for dep in manifest.exec_depends + manifest.buildtool_depends:
            assert dep.name in APT_OF_KEY, f"{package}: no apt package known for {dep.name}"
            source = APT_OF_KEY[dep.name]
            assert source in (None, "workspace") or source in apt | pip, (package, dep.name)
    # and what the README promises for `ros2 bag` on a recording
    assert {"ros-jazzy-rosbag2-storage-mcap", "python3-matplotlib"} <= apt


def test_compose_services() -> None:
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    services = compose["services"]
    assert set(services) == {"khepera-sim", "khepera-real"}
    for name, service in services.items():
        assert service["image"] == "gpfrl:jazzy"
        assert service["build"] == {"context": "..", "dockerfile": "docker/Dockerfile"}
        assert (REPO / "docker" / ".." / service["build"]["dockerfile"]).is_file()
        assert service["network_mode"] == "host", name
        env = service["environment"]
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
        assert service["volumes"] == ["gpfrl-data:/data"]
        assert service["stop_signal"] == "SIGINT"  # the nodes save and finish files on SIGINT
    sim, real = services["khepera-sim"]["command"], services["khepera-real"]["command"]
    assert sim[:4] == ["ros2", "launch", "gpfrl_bringup", "khepera_sim.launch.py"]
    assert any(arg.startswith("output:=/data/") for arg in sim)  # recorded to the volume
    assert real[:4] == ["ros2", "launch", "gpfrl_bringup", "khepera_real.launch.py"]
    assert "learning:=false" in real and "port:=/dev/rfcomm0" in real
    assert services["khepera-real"]["devices"] == ["/dev/rfcomm0:/dev/rfcomm0"]
    assert "devices" not in services["khepera-sim"]
    assert "gpfrl-data" in compose["volumes"]
    from gpfrl_bringup import graphs

    for arg in sim + real:  # arguments of the launch files' graphs
        if ":=" in arg:
            launch = sim[3] if arg in sim else real[3]
            graph = graphs.GRAPHS[launch.removesuffix(".launch.py")]()
            assert arg.split(":=")[0] in {a.name for a in graph.arguments}, arg


def test_dockerignore_keeps_build_products_and_the_venv_out() -> None:
    ignored = {line.strip() for line in (REPO / ".dockerignore").read_text().splitlines()}
    assert {".venv", "ros_ws/build", "ros_ws/install", "ros_ws/log", "runs", ".cache", ".git",
            "**/__pycache__"} <= ignored  # fmt: skip
