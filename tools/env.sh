# shellcheck shell=bash
# The workspace's environment, written once: sourced by the Makefile, tools/run-tests and
# tools/ros2run, and by hand for an interactive shell:
#
#     source tools/env.sh              # venv (ROS 2 Jazzy from PyPI) + the colcon install space
#     source tools/env.sh --underlay   # the venv alone (what `colcon build` runs in)
#
# Safe to source more than once; it never exits the calling shell.

_gpfrl_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

if [ ! -x "$_gpfrl_root/.venv/bin/python" ]; then
  echo "tools/env.sh: no virtual environment at $_gpfrl_root/.venv: run \`make venv\` first" >&2
  unset _gpfrl_root
  return 1
fi

_gpfrl_prepend() {  # _gpfrl_prepend VAR DIR: put DIR first in the path list VAR, once
  local current="${!1:-}"
  case ":$current:" in
    *":$2:"*) ;;
    *) export "$1=$2${current:+:$current}" ;;
  esac
}

export GPFRL_ROOT="$_gpfrl_root"
export VIRTUAL_ENV="$_gpfrl_root/.venv"
_gpfrl_prepend PATH "$VIRTUAL_ENV/bin"
# The ROS wheels install their share/ (message definitions, ament index) under the venv prefix.
_gpfrl_prepend AMENT_PREFIX_PATH "$VIRTUAL_ENV"
# ... and their CMake packages (ament_cmake, rosidl), which the interface package's build finds.
_gpfrl_prepend CMAKE_PREFIX_PATH "$VIRTUAL_ENV"

export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# DDS stays on this host unless the caller asks for more (e.g. ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET).
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$_gpfrl_root/.cache/numba}"
# colcon reads no per-user defaults or mixins, so every build is the Makefile's build.
export COLCON_HOME="$_gpfrl_root/.cache/colcon"

if [ "${1:-}" != "--underlay" ] && [ -f "$_gpfrl_root/ros_ws/install/setup.bash" ]; then
  # colcon's setup script: AMENT_PREFIX_PATH, PYTHONPATH and PATH for every built package.
  # It reads unset variables, so it runs without `set -u` even when the caller has it on.
  case $- in *u*) _gpfrl_nounset=1 && set +u ;; *) _gpfrl_nounset= ;; esac
  # shellcheck source=/dev/null
  source "$_gpfrl_root/ros_ws/install/setup.bash"
  if [ -n "$_gpfrl_nounset" ]; then set -u; fi
  unset _gpfrl_nounset
fi

unset -f _gpfrl_prepend
unset _gpfrl_root
