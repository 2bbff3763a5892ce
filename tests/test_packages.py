"""The four colcon packages: manifests, setup.py metadata and what the install space holds."""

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
PACKAGES = ["khepera3", "gpfrl_core", "khepera_driver", "gpfrl_sim", "gpfrl_bringup"]
# package.xml keys that are Python modules under other names; launch and launch_ros come
# with a ROS 2 install only (they are not on PyPI).
MODULE_OF_KEY = {"python3-numpy": "numpy", "python3-yaml": "yaml", "python3-serial": "serial"}
NOT_ON_PYPI = {"launch", "launch_ros"}

pytestmark = [
    pytest.mark.parametrize("package", PACKAGES),
    pytest.mark.usefixtures("ros_workspace"),
]


def _site_packages(package: str) -> Path:
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    return INSTALL / package / "lib" / version / "site-packages"


def test_manifest_matches_setup_py(package):
    manifest = parse_package(SRC / package)
    assert manifest.name == package
    assert manifest.package_format == 3
    assert manifest.get_build_type() == "ament_python"
    # The egg-info in the install space is what setup.py declared.
    (dist,) = metadata.distributions(path=[str(_site_packages(package))])
    assert (dist.metadata["Name"], dist.version) == (manifest.name, manifest.version)


def test_runtime_dependencies_are_in_the_environment(package):
    manifest = parse_package(SRC / package)
    keys = {dep.name for dep in manifest.exec_depends} - NOT_ON_PYPI
    missing = sorted(k for k in keys if importlib.util.find_spec(MODULE_OF_KEY.get(k, k)) is None)
    assert not missing, f"{package} depends on {missing}, which requirements.txt does not bring"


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
