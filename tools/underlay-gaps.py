#!/usr/bin/env python3
"""Print the package folders under DIR whose package the underlay lacks.

    python tools/underlay-gaps.py ros_ws/pip_only

DIR holds stand-ins for standard ROS packages that have no wheel on PyPI (tf2_msgs). A package
counts as present when some prefix on AMENT_PREFIX_PATH registers it in its ament index
(share/ament_index/resource_index/packages/<name>), which every ROS install and every ROS wheel
does; the stand-in is then left out of the build, so the standard package and its type hashes
are the ones used. See docs/building.md.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

_NAME = re.compile(r"<name>\s*([A-Za-z0-9_]+)\s*</name>")


def in_underlay(package: str) -> bool:
    """Whether a prefix on AMENT_PREFIX_PATH registers ``package``."""
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        marker = Path(prefix, "share", "ament_index", "resource_index", "packages", package)
        if marker.is_file():
            return True
    return False


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    root = Path(argv[1])
    gaps = []
    for manifest in sorted(root.glob("*/package.xml")):
        match = _NAME.search(manifest.read_text(encoding="utf-8"))
        if match is None:
            print(f"underlay-gaps: no <name> in {manifest}", file=sys.stderr)
            return 1
        if not in_underlay(match.group(1)):
            gaps.append(str(manifest.parent))
    print(" ".join(gaps))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv))
