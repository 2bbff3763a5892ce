"""The colcon packages (every package.xml under ros_ws/src, found, not listed): manifests,
setup.py metadata, what the install space holds, and that each package.xml declares what the
package imports and starts. The Python packages are ament_python; the interface packages
(``*_msgs``) ament_cmake with rosidl, their messages importable and their definitions
installed."""

import ast
import importlib.util
import json
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest
from catkin_pkg.package import parse_package

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws" / "src"
INSTALL = REPO / "ros_ws" / "install"
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))
# Interface packages: ament_cmake + rosidl_generate_interfaces, no Python of their own.
INTERFACES = sorted(p.parent.name for p in SRC.glob("*/msg") if p.parent.name in PACKAGES)
# Keys that are no Python module: the rosidl runtime (type support libraries).
NOT_A_MODULE = {"rosidl_default_runtime"}
# Python modules under other rosdep keys (a pip-only key ends in -pip, as rosdep names them);
# every other module is a ROS package of its own name (rclpy, std_msgs, gpfrl_core, ...).
KEY_OF_MODULE = {
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "serial": "python3-serial",
    "matplotlib": "python3-matplotlib",
    "mcap": "python3-mcap-pip",
    "gymnasium": "python3-gymnasium-pip",
    "pytest": "python3-pytest",
    "hypothesis": "python3-hypothesis",
    "rosbags": "python3-rosbags-pip",
    "foxglove": "python3-foxglove-sdk-pip",
    "websockets": "python3-websockets-pip",
}
MODULE_OF_KEY = {key: module for module, key in KEY_OF_MODULE.items()}
# launch and launch_ros come with a ROS 2 install only (they are not on PyPI).
NOT_ON_PYPI = {"launch", "launch_ros"}
# The repository's own packages (the test fixtures, the benchmarks), not ROS packages.
REPO_MODULES = {"tests", "benchmarks"}

pytestmark = pytest.mark.usefixtures("ros_workspace")
each_package = pytest.mark.parametrize("package", PACKAGES)


def _site_packages(package: str) -> Path:
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    return INSTALL / package / "lib" / version / "site-packages"


@each_package
def test_manifest_matches_setup_py(package):
    manifest = parse_package(SRC / package)
    assert manifest.name == package
    assert manifest.package_format == 3
    if package in INTERFACES:
        assert manifest.get_build_type() == "ament_cmake"
        assert "rosidl_interface_packages" in {g.name for g in manifest.member_of_groups}
        assert {d.name for d in manifest.buildtool_depends} >= {"ament_cmake",
                                                                "rosidl_default_generators"}
        assert not (SRC / package / "setup.py").exists()
        return
    assert manifest.get_build_type() == "ament_python"
    # The egg-info in the install space is what setup.py declared.
    (dist,) = metadata.distributions(path=[str(_site_packages(package))])
    assert (dist.metadata["Name"], dist.version) == (manifest.name, manifest.version)


@each_package
def test_runtime_dependencies_are_in_the_environment(package):
    manifest = parse_package(SRC / package)
    keys = {dep.name for dep in manifest.exec_depends} - NOT_ON_PYPI - NOT_A_MODULE
    missing = sorted(k for k in keys if importlib.util.find_spec(MODULE_OF_KEY.get(k, k)) is None)
    assert not missing, f"{package} depends on {missing}, which requirements.txt does not bring"


def _optional(tree: ast.AST) -> set[ast.AST]:
    """Imports inside a ``try`` that catches ImportError: the code runs without them."""
    out: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Try) and any(
            "ImportError" in ast.unparse(h.type or ast.Name("BaseException")) for h in node.handlers
        ):
            out |= {n for stmt in node.body for n in ast.walk(stmt)}
    return out


def imported_modules(path: Path) -> set[str]:
    """The top-level modules a Python file imports (anywhere in it, lazily too), the standard
    library, relative and optional imports aside."""
    tree = ast.parse(path.read_text(), str(path))
    optional = _optional(tree)
    names = set()
    for node in ast.walk(tree):
        if node in optional:
            continue
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
    roots = {name.split(".")[0] for name in names}
    return {r for r in roots if r not in sys.stdlib_module_names and r != "__future__"}


def started_packages(path: Path) -> set[str]:
    """The packages a launch file starts: the nodes of the graphs it imports from
    gpfrl_bringup.graphs, and the package of any Node(package="...") it spells out."""
    from gpfrl_bringup import graphs

    tree = ast.parse(path.read_text(), str(path))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == "gpfrl_bringup.graphs":
            for alias in node.names:
                if alias.name in graphs.GRAPHS:
                    out |= {n.package for n in graphs.GRAPHS[alias.name]().nodes}
        if isinstance(node, ast.Call) and ast.unparse(node.func).endswith("Node"):
            out |= {k.value.value for k in node.keywords
                    if k.arg == "package" and isinstance(k.value, ast.Constant)}  # fmt: skip
    return out


def needed_keys(package: str) -> tuple[dict[str, set[Path]], dict[str, set[Path]]]:
    """(rosdep key -> the files that need it) at run time and for the tests."""
    run: dict[str, set[Path]] = {}
    test: dict[str, set[Path]] = {}
    root = SRC / package
    for path in sorted(root.rglob("*.py")):
        relative = path.relative_to(root)
        if relative == Path("setup.py"):  # the build's, not the package's
            continue
        needs = test if relative.parts[0] == "test" else run
        modules = imported_modules(path) - REPO_MODULES - {package}
        if path.name.endswith(".launch.py"):
            modules |= started_packages(path) - {package}
        for module in modules:
            needs.setdefault(KEY_OF_MODULE.get(module, module), set()).add(relative)
    return run, test


@each_package
def test_the_manifest_declares_what_the_package_imports_and_starts(package):
    """Every module the package's files import and every package its launch files start is
    an exec_depend (or depend) of its package.xml; what only its tests import may be a
    test_depend instead."""
    manifest = parse_package(SRC / package)
    exec_keys = {d.name for d in manifest.exec_depends}
    test_keys = exec_keys | {d.name for d in manifest.test_depends}
    run, test = needed_keys(package)
    missing = {k: sorted(map(str, v)) for k, v in run.items() if k not in exec_keys}
    missing_tests = {k: sorted(map(str, v)) for k, v in test.items() if k not in test_keys}
    assert not missing, f"{package}/package.xml: no exec_depend for {missing}"
    assert not missing_tests, f"{package}/package.xml: no test_depend for {missing_tests}"


def test_the_manifest_check_sees_imports_and_started_packages(tmp_path):
    """The check itself: lazy, dotted and launch-started dependencies count; the standard
    library, relative and optional imports do not."""
    probe = tmp_path / "probe.launch.py"
    probe.write_text(
        "import os\nfrom . import sibling\nimport numpy.linalg\n"
        "try:\n    import numba\nexcept ImportError:\n    numba = None\n"
        "def f():\n    from matplotlib import pyplot\n"
        "from gpfrl_bringup.graphs import khepera_real\n"
        "Node(package='extra_pkg', executable='x')\n"
    )
    assert imported_modules(probe) == {"numpy", "matplotlib", "gpfrl_bringup"}
    assert started_packages(probe) == {"gpfrl_bringup", "gpfrl_core", "khepera_driver",
                                       "extra_pkg"}  # fmt: skip


@each_package
def test_install_space_holds_the_package(package, tmp_path):
    share = INSTALL / package / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / package).is_file()
    assert (share / package / "package.xml").read_bytes() == (
        SRC / package / "package.xml"
    ).read_bytes()
    for config in (SRC / package / "config").glob("*.yaml"):
        assert (share / package / "config" / config.name).is_file()
    # Imported by a fresh interpreter in the sourced environment, from another directory.
    probe = (
        "import importlib, json, sys; from ament_index_python.packages import "
        "get_package_share_directory as share; m = importlib.import_module(sys.argv[1]); "
        "print(json.dumps([m.__file__, share(sys.argv[1])]))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe, package], cwd=tmp_path, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    module_file, share_dir = json.loads(out.stdout.splitlines()[-1])
    assert Path(module_file).is_relative_to(_site_packages(package) / package)
    assert Path(share_dir) == share / package


@pytest.mark.parametrize("package", INTERFACES)
def test_interface_packages_install_their_messages(package, tmp_path):
    """Each message's definition is installed (the recorder writes it into MCAP schemas) and
    its Python class serializes, in a fresh interpreter of the sourced environment."""
    names = sorted(path.stem for path in (SRC / package / "msg").glob("*.msg"))
    assert names
    for name in names:
        installed = INSTALL / package / "share" / package / "msg" / f"{name}.msg"
        assert installed.read_bytes() == (SRC / package / "msg" / f"{name}.msg").read_bytes()
    probe = (
        "import importlib, sys; from rclpy.serialization import serialize_message as s; "
        "m = importlib.import_module(sys.argv[1] + '.msg'); "
        "print(sum(len(s(getattr(m, n)())) > 0 for n in sys.argv[2:]))"
    )
    out = subprocess.run([sys.executable, "-c", probe, package, *names], cwd=tmp_path,
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == str(len(names))


#: The type hash of the standard tf2_msgs/msg/TFMessage in ROS 2 Jazzy (as the type description
#: of the geometry2 package gives it): the stand-in must hash the same to match on the wire.
TF_MESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


def test_the_tf2_msgs_stand_in_is_the_standard_type(tmp_path):
    """Where the stand-in was built (no tf2_msgs in the underlay: the pip path), its TFMessage
    has the standard type hash; and the build picks a stand-in only when no prefix registers
    the package."""
    import os

    gaps = REPO / "tools" / "underlay-gaps.py"
    prefix = tmp_path / "prefix"
    env = {**os.environ, "AMENT_PREFIX_PATH": str(prefix)}
    run = [sys.executable, str(gaps), str(REPO / "ros_ws" / "pip_only")]
    out = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == [str(REPO / "ros_ws" / "pip_only" / "tf2_msgs")]
    marker = prefix / "share" / "ament_index" / "resource_index" / "packages" / "tf2_msgs"
    marker.parent.mkdir(parents=True)
    marker.write_text("")  # an underlay that has tf2_msgs: nothing to build
    out = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
    assert out.stdout.split() == []

    description = INSTALL / "tf2_msgs" / "share" / "tf2_msgs" / "msg" / "TFMessage.json"
    if not description.exists():
        pytest.skip("tf2_msgs comes from the underlay here (a ROS install)")
    hashes = json.loads(description.read_text())["type_hashes"]
    assert hashes[0] == {"type_name": "tf2_msgs/msg/TFMessage", "hash_string": TF_MESSAGE_HASH}
