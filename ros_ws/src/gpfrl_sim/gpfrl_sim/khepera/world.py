"""2D worlds for the simulated Khepera III: loading, validation and geometry (no ROS, no I/O
beyond reading the file).

A world file is YAML, in metres and degrees, in a map frame with x and y on the floor and z up
(REP-103)::

    name: arena                       # optional, defaults to the file's stem
    bounds: [-0.5, -0.5, 0.5, 0.5]    # optional: four walls round [xmin, ymin, xmax, ymax]
    walls:                            # thin walls (segments)
      - {from: [0.0, -0.5], to: [0.0, -0.1]}
    boxes:                            # solid rectangles, yaw in degrees (CCW)
      - {center: [0.25, 0.2], size: [0.1, 0.2], yaw: 30}
    cylinders:
      - {center: [-0.2, 0.1], radius: 0.04}
    floor: {reading: 2000, noise: 0.02}         # ground sensors: reading and sd fraction
    ground_patches:                             # darker/lighter floor areas (box or circle)
      - {center: [0.3, -0.3], size: [0.1, 0.1], yaw: 0, reading: 300}
      - {center: [-0.3, -0.3], radius: 0.05, reading: 300}
    ambient: {reading: 4000, noise: 0.01}       # the ``O`` reply (ambient light)
    start: {x: 0.0, y: 0.0, yaw: 90}            # the robot's start pose

Every obstacle becomes segments (walls, the four sides of boxes and of ``bounds``) or circles
(cylinders): :class:`World` holds them as arrays for the ray and collision kernels. A mistake
raises :class:`WorldError` naming the key (``boxes[1].size: must be 2 numbers > 0``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory
from numpy.typing import NDArray

from gpfrl_core.jit import kernel

#: Keys a world file may hold.
TOP_KEYS = {"name", "bounds", "walls", "boxes", "cylinders", "floor", "ground_patches", "ambient",
            "start"}  # fmt: skip


class WorldError(ValueError):
    """A world file that cannot be used; the message names the key."""


@dataclass
class World:
    """Obstacles as arrays: ``segments`` (n, 4) rows x1, y1, x2, y2; ``circles`` (m, 3) rows
    cx, cy, r; ground patches as ``patch_boxes`` (p, 6) rows cx, cy, half_w, half_h, yaw (rad),
    reading and ``patch_circles`` (q, 4) rows cx, cy, r, reading."""

    name: str
    segments: NDArray[np.float64]
    circles: NDArray[np.float64]
    patch_boxes: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 6)))
    patch_circles: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))
    floor_reading: float = 2000.0
    floor_noise: float = 0.02
    ambient_reading: float = 4000.0
    ambient_noise: float = 0.01
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y (m), yaw (rad)
    source: str = "<dict>"

    def clearance(self, x: float, y: float) -> float:
        """Distance (m) from the point to the nearest obstacle surface (negative inside a
        cylinder; ``inf`` in an empty world)."""
        return float(clearance(x, y, self.segments, self.circles))


# --- geometry kernels ----------------------------------------------------------------------


@kernel
def ray_distance(
    ox: float, oy: float, dx: float, dy: float, segments: NDArray[np.float64],
    circles: NDArray[np.float64], max_range: float,
) -> float:  # fmt: skip
    """Distance along the unit ray (ox, oy) + t (dx, dy), t in [0, max_range], to the first
    segment or circle it meets; ``inf`` when none is within ``max_range``. A ray that starts
    inside a circle hits it at 0."""
    best = math.inf
    for k in range(segments.shape[0]):
        x1, y1 = segments[k, 0], segments[k, 1]
        ex, ey = segments[k, 2] - x1, segments[k, 3] - y1
        denom = dx * ey - dy * ex
        if abs(denom) < 1e-15:
            continue
        wx, wy = x1 - ox, y1 - oy
        t = (wx * ey - wy * ex) / denom
        u = (wx * dy - wy * dx) / denom
        if 0.0 <= t < best and -1e-12 <= u <= 1.0 + 1e-12:
            best = t
    for k in range(circles.shape[0]):
        cx, cy, r = circles[k, 0] - ox, circles[k, 1] - oy, circles[k, 2]
        b = cx * dx + cy * dy
        c = cx * cx + cy * cy - r * r
        if c <= 0.0:
            return 0.0
        disc = b * b - c
        if disc < 0.0 or b <= 0.0:
            continue
        t = b - math.sqrt(disc)
        if 0.0 <= t < best:
            best = t
    return best if best <= max_range else math.inf


@kernel
def segment_closest(px: float, py: float, x1: float, y1: float, x2: float,
                    y2: float) -> tuple[float, float]:  # fmt: skip
    """The point of the segment nearest the point."""
    ex, ey = x2 - x1, y2 - y1
    length2 = ex * ex + ey * ey
    t = 0.0 if length2 == 0.0 else ((px - x1) * ex + (py - y1) * ey) / length2
    t = min(max(t, 0.0), 1.0)
    return x1 + t * ex, y1 + t * ey


@kernel
def segment_distance(px: float, py: float, x1: float, y1: float, x2: float, y2: float) -> float:
    """Distance from the point to the segment."""
    qx, qy = segment_closest(px, py, x1, y1, x2, y2)
    qx, qy = qx - px, qy - py
    return math.sqrt(qx * qx + qy * qy)


@kernel
def clearance(
    x: float, y: float, segments: NDArray[np.float64], circles: NDArray[np.float64]
) -> float:
    """Distance from the point to the nearest obstacle surface (negative inside a circle)."""
    best = math.inf
    for k in range(segments.shape[0]):
        d = segment_distance(x, y, segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3])
        best = min(best, d)
    for k in range(circles.shape[0]):
        d = math.hypot(x - circles[k, 0], y - circles[k, 1]) - circles[k, 2]
        best = min(best, d)
    return best


@kernel
def floor_reading(
    x: float, y: float, patch_boxes: NDArray[np.float64], patch_circles: NDArray[np.float64],
    default: float,
) -> float:  # fmt: skip
    """The ground reading under the point: the last patch that holds it, else ``default``."""
    value = default
    for k in range(patch_boxes.shape[0]):
        c, s = math.cos(patch_boxes[k, 4]), math.sin(patch_boxes[k, 4])
        rx, ry = x - patch_boxes[k, 0], y - patch_boxes[k, 1]
        u, v = c * rx + s * ry, -s * rx + c * ry
        if abs(u) <= patch_boxes[k, 2] and abs(v) <= patch_boxes[k, 3]:
            value = patch_boxes[k, 5]
    for k in range(patch_circles.shape[0]):
        if math.hypot(x - patch_circles[k, 0], y - patch_circles[k, 1]) <= patch_circles[k, 2]:
            value = patch_circles[k, 3]
    return value


# --- loading and validation ----------------------------------------------------------------


def _numbers(value: Any, n: int, where: str, positive: bool = False) -> list[float]:
    ok = isinstance(value, list | tuple) and len(value) == n
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    out = [float(v) for v in value] if ok else []
    ok = ok and all(math.isfinite(v) and (not positive or v > 0) for v in out)
    if not ok:
        raise WorldError(f"{where}: must be {n} {'numbers > 0' if positive else 'finite numbers'}"
                         f", got {value!r}")  # fmt: skip
    return out


def _number(value: Any, where: str, minimum: float | None = None, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise WorldError(f"{where}: must be a finite number, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise WorldError(f"{where}: must be {'>' if strict else '>='} {minimum:g}, got {value!r}")
    return float(value)


def _mapping(value: Any, where: str, keys: set[str], required: set[str]) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise WorldError(f"{where}: must be a mapping, got {value!r}")
    for key in value:
        if key not in keys:
            raise WorldError(f"{where}.{key}: unknown key (expected one of {sorted(keys)})")
    for key in sorted(required):
        if key not in value:
            raise WorldError(f"{where}.{key}: missing")
    return value


def _list(value: Any, where: str) -> list[Any]:
    if value is None:
        return []
    if not isinstance(value, list):
        raise WorldError(f"{where}: must be a list, got {value!r}")
    return value


def box_corners(cx: float, cy: float, sx: float, sy: float, yaw: float) -> NDArray[np.float64]:
    """The four corners (4, 2) of a box, counter-clockwise."""
    c, s = math.cos(yaw), math.sin(yaw)
    local = np.array([(-sx, -sy), (sx, -sy), (sx, sy), (-sx, sy)]) / 2.0
    return local @ np.array([[c, s], [-s, c]]) + (cx, cy)


def _box_segments(corners: NDArray[np.float64]) -> list[list[float]]:
    return [[*corners[i], *corners[(i + 1) % 4]] for i in range(4)]


def world_from_dict(data: Any, name: str = "world", source: str = "<dict>") -> World:
    """Validate a world mapping (as parsed from YAML) and build its :class:`World`."""
    data = _mapping(data if data is not None else {}, "world", TOP_KEYS, set())
    segments: list[list[float]] = []
    circles: list[list[float]] = []
    if data.get("bounds") is not None:
        x0, y0, x1, y1 = _numbers(data["bounds"], 4, "bounds")
        if not (x1 > x0 and y1 > y0):
            raise WorldError(f"bounds: must be [xmin, ymin, xmax, ymax] with max > min, "
                             f"got {data['bounds']!r}")  # fmt: skip
        segments += _box_segments(np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    for i, wall in enumerate(_list(data.get("walls"), "walls")):
        w = _mapping(wall, f"walls[{i}]", {"from", "to"}, {"from", "to"})
        a, b = _numbers(w["from"], 2, f"walls[{i}].from"), _numbers(w["to"], 2, f"walls[{i}].to")
        if a == b:
            raise WorldError(f"walls[{i}]: from and to are the same point")
        segments.append([*a, *b])
    for i, box in enumerate(_list(data.get("boxes"), "boxes")):
        b = _mapping(box, f"boxes[{i}]", {"center", "size", "yaw"}, {"center", "size"})
        cx, cy = _numbers(b["center"], 2, f"boxes[{i}].center")
        sx, sy = _numbers(b["size"], 2, f"boxes[{i}].size", positive=True)
        yaw = math.radians(_number(b.get("yaw", 0.0), f"boxes[{i}].yaw"))
        segments += _box_segments(box_corners(cx, cy, sx, sy, yaw))
    for i, cyl in enumerate(_list(data.get("cylinders"), "cylinders")):
        c = _mapping(cyl, f"cylinders[{i}]", {"center", "radius"}, {"center", "radius"})
        cx, cy = _numbers(c["center"], 2, f"cylinders[{i}].center")
        circles.append([cx, cy, _number(c["radius"], f"cylinders[{i}].radius", 0.0, True)])
    patch_boxes: list[list[float]] = []
    patch_circles: list[list[float]] = []
    for i, patch in enumerate(_list(data.get("ground_patches"), "ground_patches")):
        where = f"ground_patches[{i}]"
        p = _mapping(patch, where, {"center", "size", "yaw", "radius", "reading"},
                     {"center", "reading"})  # fmt: skip
        cx, cy = _numbers(p["center"], 2, f"{where}.center")
        reading = _number(p["reading"], f"{where}.reading", 0.0)
        if ("size" in p) == ("radius" in p):
            raise WorldError(f"{where}: needs either size (a box) or radius (a circle)")
        if "size" in p:
            sx, sy = _numbers(p["size"], 2, f"{where}.size", positive=True)
            yaw = math.radians(_number(p.get("yaw", 0.0), f"{where}.yaw"))
            patch_boxes.append([cx, cy, sx / 2.0, sy / 2.0, yaw, reading])
        else:
            if "yaw" in p:
                raise WorldError(f"{where}.yaw: a circle has no yaw")
            patch_circles.append([cx, cy, _number(p["radius"], f"{where}.radius", 0.0, True),
                                  reading])  # fmt: skip
    floor = _mapping(data.get("floor") or {}, "floor", {"reading", "noise"}, set())
    ambient = _mapping(data.get("ambient") or {}, "ambient", {"reading", "noise"}, set())
    start = _mapping(data.get("start") or {}, "start", {"x", "y", "yaw"}, set())
    world = World(
        name=str(data.get("name") or name),
        segments=np.array(segments, dtype=np.float64).reshape(-1, 4),
        circles=np.array(circles, dtype=np.float64).reshape(-1, 3),
        patch_boxes=np.array(patch_boxes, dtype=np.float64).reshape(-1, 6),
        patch_circles=np.array(patch_circles, dtype=np.float64).reshape(-1, 4),
        floor_reading=_number(floor.get("reading", 2000.0), "floor.reading", 0.0),
        floor_noise=_number(floor.get("noise", 0.02), "floor.noise", 0.0),
        ambient_reading=_number(ambient.get("reading", 4000.0), "ambient.reading", 0.0),
        ambient_noise=_number(ambient.get("noise", 0.01), "ambient.noise", 0.0),
        start=(
            _number(start.get("x", 0.0), "start.x"),
            _number(start.get("y", 0.0), "start.y"),
            math.radians(_number(start.get("yaw", 0.0), "start.yaw")),
        ),
        source=source,
    )
    return world


def _worlds_folder() -> Path:
    """The install space's ``share/gpfrl_sim/worlds``, found through the ament index."""
    try:
        return Path(get_package_share_directory("gpfrl_sim")) / "worlds"
    except PackageNotFoundError:
        raise WorldError("gpfrl_sim is not in the ament index: is the workspace sourced?") from None


def shipped_world(name: str) -> Path:
    """The path of a world shipped with the package (``share/gpfrl_sim/worlds/<name>.yaml``)."""
    path = _worlds_folder() / f"{name}.yaml"
    if not path.is_file():
        raise WorldError(f"no shipped world {name!r} (looked in {path.parent})")
    return path


def shipped_worlds() -> list[str]:
    """Names of the shipped worlds."""
    try:
        folder = _worlds_folder()
    except WorldError:
        return []
    return sorted(p.stem for p in folder.glob("*.yaml"))


def load_world(spec: str | Path) -> World:
    """Load a world from a YAML path or the name of a shipped world (``arena``)."""
    text = str(spec)
    path = Path(text).expanduser()
    if not (path.suffix in (".yaml", ".yml") or "/" in text):
        path = shipped_world(text)
    if not path.is_file():
        raise WorldError(f"world file {str(path)!r} does not exist "
                         f"(shipped worlds: {', '.join(shipped_worlds()) or 'none'})")  # fmt: skip
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise WorldError(f"{path}: not valid YAML: {error}") from None
    try:
        return world_from_dict(data, name=path.stem, source=str(path))
    except WorldError as error:
        raise WorldError(f"{path}: {error}") from None
