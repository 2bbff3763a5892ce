"""Point the ROS wheels' CMake exports at this venv's interpreter (run by tools/make-venv).

The ROS 2 wheels were built in a manylinux image, and the CMake targets they export name that
image's Python and numpy include directories (``/opt/python/cp311-cp311/...``). CMake refuses
an imported target whose include directory does not exist, so building an interface package
(``rosidl_generate_interfaces``) against the wheels fails until those two paths are replaced by
this interpreter's. Only files under the venv's ``share/*/cmake/`` are touched; running it
again changes nothing. See docs/building.md.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

#: The build image's Python headers and numpy headers, as the exported targets spell them.
PYTHON_INCLUDE = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
NUMPY_INCLUDE = re.compile(
    r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include"
)


def fix(prefix: Path) -> list[Path]:
    """Rewrite the build image's include paths in ``prefix/share/*/cmake/*.cmake``; the files
    changed."""
    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = []
    for path in sorted(prefix.glob("share/*/cmake/*.cmake")):
        text = path.read_text()
        new = NUMPY_INCLUDE.sub(numpy_include, text)  # the longer pattern first
        new = PYTHON_INCLUDE.sub(python_include, new)
        if new != text:
            path.write_text(new)
            changed.append(path)
    return changed


if __name__ == "__main__":
    changed = fix(Path(sys.prefix))
    print(f"tools/fix-ros-cmake.py: {len(changed)} CMake files point at {sys.prefix}'s headers")
