"""Generated worlds of five characters and random start poses for the simulated Khepera III
(no ROS, no I/O: pure functions of a character and a seed).

:func:`generate` builds a world mapping of the format of :mod:`gpfrl_sim.khepera.world` (the
shipped YAML files' format; :func:`world_dict` gives the mapping, to write as YAML) and
validates it through :func:`~gpfrl_sim.khepera.world.world_from_dict`, so a generated world is
checked as a world file is. Every world is a walled pen of about the shipped arena's size
(1.2 m x 1.0 m up to 2 m x 2 m) with obstacles of one character (:data:`CHARACTERS`):

* ``open``: few thin obstacles, poles (cylinders of 1-2.5 cm radius) and boards (1.2-2 cm thick),
  far apart;
* ``cluttered``: many small boxes and cylinders (4-12 cm) at random angles, 8 cm or more apart;
* ``narrow``: corridors 0.27-0.35 m wide (the robot is 0.135 m across) running round one or two
  islands, with bumps on the walls (narrowing it to 0.22 m at least);
* ``dead_ends``: boards forming U-traps (0.18-0.30 m wide, 0.2-0.35 m deep, open to one side)
  and boards standing out of the walls;
* ``concave``: a V of two boards meeting at 30-75 degrees (a sharp inner corner), a block
  filling a corner of the pen (an L-shaped room) or a second V, and a pole.

Obstacles never overlap each other (except the boards of one U or V, which meet) and keep
clear of the world's start pose; a world is accepted only when the free space the start lies
in (the positions the body's centre can reach, :func:`free_space`) is large enough, else the
next attempt of the same seed is tried: a (character, seed) pair always gives the same world.

:func:`random_start` draws a pose in the start's free space with clearance of at least the
body's radius plus a margin, and a uniform yaw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from gpfrl_sim.khepera.robot_sim import COLLISION_RADIUS
from gpfrl_sim.khepera.world import World, WorldError, load_world, world_from_dict

#: The characters :func:`generate` knows, in a fixed order (its index seeds the generator).
CHARACTERS = ("open", "cluttered", "narrow", "dead_ends", "concave")
#: Clearance of a start pose beyond the body's radius (m).
START_MARGIN = 0.05
#: Clearance beyond the body's radius on each side (m) that a passage must leave for
#: :func:`random_start` to count it as a way out: a start is drawn only where the positions of
#: that clearance connect to the room at large (the largest such region), not in a pocket the
#: robot can leave only by squeezing through a gap narrower than its body and 4 cm (where its
#: side sensors read several times the avoidance task's collision level).
PASSAGE_MARGIN = 0.02
#: Grid of :func:`free_space` (m per cell).
CELL = 0.01
#: A world is accepted when its start's free space covers at least this much (m^2) and this
#: fraction of the pen.
MIN_FREE_AREA = 0.2
MIN_FREE_FRACTION = 0.2
BOARD = (0.012, 0.02)  # thickness of a board (m), range
ATTEMPTS = 100


# --- shapes (for placement only; the world holds segments and circles) ---------------------


@dataclass(frozen=True)
class _Box:
    cx: float
    cy: float
    sx: float
    sy: float
    yaw: float  # rad

    def sdf(self, px: NDArray[np.float64], py: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance of the points to the box (negative inside)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        rx, ry = px - self.cx, py - self.cy
        qx = np.abs(c * rx + s * ry) - self.sx / 2.0
        qy = np.abs(-s * rx + c * ry) - self.sy / 2.0
        outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
        return outside + np.minimum(np.maximum(qx, qy), 0.0)

    def samples(self) -> NDArray[np.float64]:
        """Points along the outline, 1 cm or closer apart (n, 2)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        hx, hy = self.sx / 2.0, self.sy / 2.0
        corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
        points = []
        for i in range(4):
            (ax, ay), (bx, by) = corners[i], corners[(i + 1) % 4]
            n = max(2, math.ceil(math.hypot(bx - ax, by - ay) / 0.01) + 1)
            t = np.linspace(0.0, 1.0, n)
            points.append(np.column_stack([ax + t * (bx - ax), ay + t * (by - ay)]))
        local = np.vstack(points)
        return local @ np.array([[c, s], [-s, c]]) + (self.cx, self.cy)

    def entry(self) -> dict[str, Any]:
        return {"center": [round(self.cx, 4), round(self.cy, 4)],
                "size": [round(self.sx, 4), round(self.sy, 4)],
                "yaw": round(math.degrees(self.yaw), 3)}  # fmt: skip


@dataclass(frozen=True)
class _Cylinder:
    cx: float
    cy: float
    r: float

    def sdf(self, px: NDArray[np.float64], py: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.hypot(px - self.cx, py - self.cy) - self.r

    def samples(self) -> NDArray[np.float64]:
        n = max(8, math.ceil(2 * math.pi * self.r / 0.01))
        a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        return np.column_stack([self.cx + self.r * np.cos(a), self.cy + self.r * np.sin(a)])

    def entry(self) -> dict[str, Any]:
        return {"center": [round(self.cx, 4), round(self.cy, 4)], "radius": round(self.r, 4)}


_Shape = _Box | _Cylinder


def _board(x0: float, y0: float, angle: float, length: float, thick: float) -> _Box:
    """A board from (x0, y0) ``length`` m along ``angle`` (its end face centred there)."""
    return _Box(x0 + 0.5 * length * math.cos(angle), y0 + 0.5 * length * math.sin(angle),
                length, thick, angle)  # fmt: skip


def _gap(a: list[_Shape], b: list[_Shape]) -> float:
    """Approximate distance between two groups of shapes (negative when they overlap): the
    least signed distance of either group's outline points to the other group."""
    best = math.inf
    for p in a:
        pts = p.samples()
        for q in b:
            best = min(best, float(q.sdf(pts[:, 0], pts[:, 1]).min()))
    for q in b:
        pts = q.samples()
        for p in a:
            best = min(best, float(p.sdf(pts[:, 0], pts[:, 1]).min()))
    return best


class _Room:
    """A pen [-w/2, w/2] x [-h/2, h/2] and the obstacle groups placed in it."""

    def __init__(self, rng: np.random.Generator, w: float, h: float) -> None:
        self.rng, self.w, self.h = rng, w, h
        self.groups: list[list[_Shape]] = []

    def inside(self, group: list[_Shape], margin: float) -> bool:
        """Every outline point at least ``margin`` inside the pen's walls (a touch: 0)."""
        pts = np.vstack([s.samples() for s in group])
        return bool(np.all(np.abs(pts[:, 0]) <= self.w / 2 - margin + 1e-9)
                    and np.all(np.abs(pts[:, 1]) <= self.h / 2 - margin + 1e-9))  # fmt: skip

    def add(self, group: list[_Shape], gap: float, wall_gap: float) -> bool:
        """Place the group if it lies ``wall_gap`` inside the pen and ``gap`` from the others."""
        if not self.inside(group, wall_gap):
            return False
        if any(_gap(group, g) < gap for g in self.groups):
            return False
        self.groups.append(group)
        return True

    def point(self, margin: float) -> tuple[float, float]:
        """A uniform point at least ``margin`` inside the walls."""
        return (float(self.rng.uniform(-self.w / 2 + margin, self.w / 2 - margin)),
                float(self.rng.uniform(-self.h / 2 + margin, self.h / 2 - margin)))  # fmt: skip

    def start(self) -> dict[str, float]:
        """A start pose clear of every obstacle and wall by the body's radius plus the margin
        (and 1 cm more); raises WorldError when none is found."""
        need = COLLISION_RADIUS + START_MARGIN + 0.01
        for _ in range(2000):
            x, y = self.point(need)
            shapes = [s for g in self.groups for s in g]
            if all(float(s.sdf(np.array([x]), np.array([y]))[0]) >= need for s in shapes):
                return {"x": round(x, 4), "y": round(y, 4),
                        "yaw": round(float(self.rng.uniform(-180.0, 180.0)), 2)}  # fmt: skip
        raise WorldError("no room for the start")

    def mapping(self, name: str) -> dict[str, Any]:
        shapes = [s for g in self.groups for s in g]
        return {
            "name": name,
            "bounds": [round(-self.w / 2, 4), round(-self.h / 2, 4), round(self.w / 2, 4),
                       round(self.h / 2, 4)],
            "boxes": [s.entry() for s in shapes if isinstance(s, _Box)],
            "cylinders": [s.entry() for s in shapes if isinstance(s, _Cylinder)],
            "start": self.start(),
        }  # fmt: skip


def _pen(rng: np.random.Generator, w: tuple[float, float], h: tuple[float, float]) -> _Room:
    return _Room(rng, round(float(rng.uniform(*w)), 2), round(float(rng.uniform(*h)), 2))


def _fill(room: _Room, make: Any, count: int, gap: float, wall_gap: float,
          tries: int = 400) -> None:  # fmt: skip
    """Place ``count`` groups from ``make()`` (fewer if they do not fit in ``tries``)."""
    placed = 0
    for _ in range(tries):
        if placed >= count:
            return
        placed += room.add(make(), gap, wall_gap)


# --- the characters ------------------------------------------------------------------------


def _open(rng: np.random.Generator) -> _Room:
    room = _pen(rng, (1.4, 2.0), (1.2, 2.0))

    def make() -> list[_Shape]:
        x, y = room.point(0.2)
        if rng.random() < 0.5:
            return [_Cylinder(x, y, float(rng.uniform(0.01, 0.025)))]
        return [_Box(x, y, float(rng.uniform(0.15, 0.4)), float(rng.uniform(*BOARD)),
                     float(rng.uniform(-math.pi, math.pi)))]  # fmt: skip

    _fill(room, make, int(rng.integers(3, 6)), gap=0.3, wall_gap=0.2)
    return room


def _cluttered(rng: np.random.Generator) -> _Room:
    room = _pen(rng, (1.2, 1.6), (1.0, 1.4))

    def make() -> list[_Shape]:
        x, y = room.point(0.05)
        if rng.random() < 0.35:
            return [_Cylinder(x, y, float(rng.uniform(0.02, 0.05)))]
        return [_Box(x, y, float(rng.uniform(0.04, 0.12)), float(rng.uniform(0.04, 0.12)),
                     float(rng.uniform(-math.pi, math.pi)))]  # fmt: skip

    _fill(room, make, int(rng.integers(12, 19)), gap=0.08, wall_gap=0.05)
    return room


def _narrow(rng: np.random.Generator) -> _Room:
    room = _pen(rng, (1.4, 2.0), (1.0, 1.6))
    corridor = float(rng.uniform(0.27, 0.35))
    islands = 2 if room.w >= 1.6 and rng.random() < 0.6 else 1
    along_x = room.w >= room.h
    long_side, short_side = (room.w, room.h) if along_x else (room.h, room.w)
    size = (long_side - (islands + 1) * corridor) / islands
    for k in range(islands):
        centre = -long_side / 2 + corridor + size / 2 + k * (size + corridor)
        sx, sy = size, short_side - 2 * corridor
        box = _Box(centre, 0.0, sx, sy, 0.0) if along_x else _Box(0.0, centre, sy, sx, 0.0)
        room.groups.append([box])
    # bumps: half cylinders standing out of the pen's walls (the corridor narrows to >= 0.22 m)
    for _ in range(int(rng.integers(0, 3))):
        r = float(rng.uniform(0.02, max(0.021, min(0.06, corridor - 0.22))))
        side = int(rng.integers(4))
        t = float(rng.uniform(-0.35, 0.35))
        x, y = [(t * room.w, -room.h / 2), (room.w / 2, t * room.h), (t * room.w, room.h / 2),
                (-room.w / 2, t * room.h)][side]  # fmt: skip
        bump = [_Cylinder(x, y, r)]
        if all(_gap(bump, g) >= 0.25 for g in room.groups[islands:]):
            room.groups.append(bump)
    return room


def _u_trap(rng: np.random.Generator, x: float, y: float, angle: float) -> list[_Shape]:
    """Three boards: a back and two sides, open towards ``angle`` from the back's centre."""
    width, depth = float(rng.uniform(0.18, 0.30)), float(rng.uniform(0.2, 0.35))
    t = float(rng.uniform(*BOARD))
    c, s = math.cos(angle), math.sin(angle)
    half = width / 2 + t / 2  # the sides' centre lines
    back = _Box(x, y, t, width + 2 * t, angle)
    left = _board(x - s * half - c * t / 2, y + c * half - s * t / 2, angle, depth + t / 2, t)
    right = _board(x + s * half - c * t / 2, y - c * half - s * t / 2, angle, depth + t / 2, t)
    return [back, left, right]


def _dead_ends(rng: np.random.Generator) -> _Room:
    room = _pen(rng, (1.4, 2.0), (1.2, 1.8))

    def trap() -> list[_Shape]:
        x, y = room.point(0.3)
        return _u_trap(rng, x, y, float(rng.uniform(-math.pi, math.pi)))

    _fill(room, trap, int(rng.integers(1, 3)), gap=0.25, wall_gap=0.15)

    def spur() -> list[_Shape]:
        side = int(rng.integers(4))
        t = float(rng.uniform(-0.3, 0.3))
        x, y, angle = [(t * room.w, -room.h / 2, math.pi / 2), (room.w / 2, t * room.h, math.pi),
                       (t * room.w, room.h / 2, -math.pi / 2), (-room.w / 2, t * room.h, 0.0)
                       ][side]  # fmt: skip
        angle += float(rng.uniform(-0.5, 0.5))
        return [_board(x, y, angle, float(rng.uniform(0.25, 0.5)), float(rng.uniform(*BOARD)))]

    _fill(room, spur, int(rng.integers(1, 4)), gap=0.25, wall_gap=-0.03)
    return room


def _vee(rng: np.random.Generator, x: float, y: float, facing: float) -> list[_Shape]:
    """Two boards from the apex (x, y), the opening towards ``facing``."""
    half = 0.5 * math.radians(float(rng.uniform(30.0, 75.0)))
    t = float(rng.uniform(*BOARD))
    return [_board(x, y, facing + side * half, float(rng.uniform(0.3, 0.5)), t)
            for side in (-1.0, 1.0)]  # fmt: skip


def _concave(rng: np.random.Generator) -> _Room:
    room = _pen(rng, (1.4, 2.0), (1.2, 1.8))

    def vee() -> list[_Shape]:
        x, y = room.point(0.15)
        towards = math.atan2(-y, -x) + float(rng.uniform(-0.8, 0.8))  # open to the room
        return _vee(rng, x, y, towards)

    if rng.random() < 0.5:  # an L-shaped room: a block filling one corner
        bw, bh = room.w * float(rng.uniform(0.25, 0.4)), room.h * float(rng.uniform(0.25, 0.4))
        sx, sy = rng.choice([-1.0, 1.0], size=2)
        room.groups.append([_Box(sx * (room.w - bw) / 2, sy * (room.h - bh) / 2, bw, bh, 0.0)])
        _fill(room, vee, 1, gap=0.25, wall_gap=0.1)
    else:
        _fill(room, vee, 2, gap=0.25, wall_gap=0.1)

    def pole() -> list[_Shape]:
        x, y = room.point(0.2)
        return [_Cylinder(x, y, float(rng.uniform(0.015, 0.03)))]

    _fill(room, pole, 1, gap=0.3, wall_gap=0.2)
    return room


_BUILDERS = {"open": _open, "cluttered": _cluttered, "narrow": _narrow,
             "dead_ends": _dead_ends, "concave": _concave}  # fmt: skip


# --- free space and start poses ------------------------------------------------------------


def _extent(world: World) -> tuple[float, float, float, float]:
    """The bounding box of the world's obstacles (xmin, ymin, xmax, ymax)."""
    xs = [world.segments[:, 0], world.segments[:, 2], world.circles[:, 0] - world.circles[:, 2],
          world.circles[:, 0] + world.circles[:, 2]]  # fmt: skip
    ys = [world.segments[:, 1], world.segments[:, 3], world.circles[:, 1] - world.circles[:, 2],
          world.circles[:, 1] + world.circles[:, 2]]  # fmt: skip
    x, y = np.concatenate(xs), np.concatenate(ys)
    if x.size == 0:
        raise WorldError(f"world {world.name!r} has no obstacles: no pen to draw starts in")
    return float(x.min()), float(y.min()), float(x.max()), float(y.max())


def _clearance_grid(world: World, xs: NDArray[np.float64],
                    ys: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """Clearance (as :meth:`World.clearance`) at every grid point (len(ys), len(xs))."""
    px, py = np.meshgrid(xs, ys)
    best = np.full(px.shape, np.inf)
    for x1, y1, x2, y2 in world.segments:
        ex, ey = x2 - x1, y2 - y1
        length2 = ex * ex + ey * ey
        t = np.clip(((px - x1) * ex + (py - y1) * ey) / length2, 0.0, 1.0)
        np.minimum(best, np.hypot(x1 + t * ex - px, y1 + t * ey - py), out=best)
    for cx, cy, r in world.circles:
        np.minimum(best, np.hypot(px - cx, py - cy) - r, out=best)
    return best


@dataclass(frozen=True)
class FreeSpace:
    """The grid of :func:`free_space`: cell centres ``xs``, ``ys``, each cell's ``clearance``
    (m) and ``region``, True where the body's centre can be and reach the world's start."""

    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    clearance: NDArray[np.float64]  # (len(ys), len(xs))
    region: NDArray[np.bool_]
    pen_area: float  # m^2, the extent of the obstacles

    @property
    def area(self) -> float:
        """m^2 of the start's free space."""
        return float(self.region.sum()) * CELL * CELL


def free_space(world: World, radius: float = COLLISION_RADIUS) -> FreeSpace:
    """The positions the body's centre can take (clearance >= ``radius``) that connect, cell
    to neighbouring cell on a 1 cm grid, to the world's start (or, if the start is not free,
    to the place of the largest clearance)."""
    x0, y0, x1, y1 = _extent(world)
    xs = np.arange(x0 + CELL / 2, x1, CELL)
    ys = np.arange(y0 + CELL / 2, y1, CELL)
    room = _clearance_grid(world, xs, ys)
    free = room >= radius
    region = np.zeros(free.shape, dtype=bool)
    si = round((world.start[1] - ys[0]) / CELL) if ys.size else -1
    sj = round((world.start[0] - xs[0]) / CELL) if xs.size else -1
    if 0 <= si < free.shape[0] and 0 <= sj < free.shape[1] and free[si, sj]:
        region[si, sj] = True
    elif free.any():  # (the start is not free: grow from the roomiest place instead)
        region[np.unravel_index(int(np.argmax(np.where(free, room, -np.inf))), free.shape)] = True
    return FreeSpace(xs, ys, room, _flood(region, free), (x1 - x0) * (y1 - y0))


def _flood(region: NDArray[np.bool_], free: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """``region`` grown into ``free`` neighbouring cells (4-connected) until nothing changes."""
    while True:
        grown = region.copy()
        grown[1:, :] |= region[:-1, :]
        grown[:-1, :] |= region[1:, :]
        grown[:, 1:] |= region[:, :-1]
        grown[:, :-1] |= region[:, 1:]
        grown &= free
        if np.array_equal(grown, region):
            return region
        region = grown


def room_at_large(space: FreeSpace, clearance: float) -> NDArray[np.bool_]:
    """The largest connected region of ``space`` where the clearance is at least
    ``clearance`` (cells of :class:`FreeSpace`'s grid)."""
    left = space.region & (space.clearance >= clearance)
    best = np.zeros(left.shape, dtype=bool)
    while left.sum() > best.sum():  # a region larger than the best may still be left
        seed = np.zeros(left.shape, dtype=bool)
        seed[np.unravel_index(int(np.argmax(left)), left.shape)] = True
        part = _flood(seed, left)
        if part.sum() > best.sum():
            best = part
        left &= ~part
    return best


def random_start(world: World, rng: np.random.Generator, margin: float = START_MARGIN,
                 radius: float = COLLISION_RADIUS, space: FreeSpace | None = None,
                 passage: float = PASSAGE_MARGIN) -> tuple[float, float, float]:  # fmt: skip
    """A pose (x, y m, yaw rad) drawn uniformly from the start's free space where the
    clearance is at least ``radius + margin`` and that joins the room at large through
    passages of clearance ``radius + passage`` (:func:`room_at_large`; ``passage`` 0: any
    the body fits through), the yaw uniform in [-pi, pi). A draw in a pocket is drawn again
    from the same generator, so the draws that were never in one stay as they were. Raises
    WorldError when there is no such place."""
    space = space or free_space(world, radius)
    need = radius + margin
    cells = np.argwhere(space.region & (space.clearance >= need))
    room = room_at_large(space, radius + passage) if passage > 0.0 else space.region
    if cells.size == 0 or not room[cells[:, 0], cells[:, 1]].any():
        raise WorldError(f"world {world.name!r}: no place with clearance {need:.3f} m"
                         + (f" in its room at large ({passage:.3f} m passages)"
                            if passage > 0.0 and cells.size else ""))  # fmt: skip
    for _ in range(1000):
        i, j = cells[int(rng.integers(len(cells)))]
        x = float(space.xs[j] + rng.uniform(-CELL / 2, CELL / 2))
        y = float(space.ys[i] + rng.uniform(-CELL / 2, CELL / 2))
        if world.clearance(x, y) >= need and room[i, j]:
            return x, y, float(rng.uniform(-math.pi, math.pi))
    i, j = cells[room[cells[:, 0], cells[:, 1]]][0]  # (every jitter missed: centres are clear)
    return float(space.xs[j]), float(space.ys[i]), float(rng.uniform(-math.pi, math.pi))


def feasible(world: World, radius: float = COLLISION_RADIUS) -> bool:
    """The world's start has clearance ``radius + START_MARGIN`` and its free space covers at
    least :data:`MIN_FREE_AREA` and :data:`MIN_FREE_FRACTION` of the pen, with room for start
    poses (a few hundred cells of that clearance)."""
    if world.clearance(*world.start[:2]) < radius + START_MARGIN:
        return False
    space = free_space(world, radius)
    starts = int((space.region & (space.clearance >= radius + START_MARGIN)).sum())
    return (space.area >= max(MIN_FREE_AREA, MIN_FREE_FRACTION * space.pen_area)
            and starts * CELL * CELL >= 0.02)  # fmt: skip


# --- the generator -------------------------------------------------------------------------


def world_name(character: str, seed: int) -> str:
    """The name of a generated world (``cluttered_1003``)."""
    return f"{character}_{seed}"


def world_dict(character: str, seed: int) -> dict[str, Any]:
    """The world mapping (the YAML file's content) of ``character`` for ``seed``."""
    if character not in _BUILDERS:
        raise WorldError(f"unknown world character {character!r} (one of {', '.join(CHARACTERS)})")
    if seed < 0:
        raise WorldError(f"seed must be >= 0, got {seed}")
    index = CHARACTERS.index(character)
    for attempt in range(ATTEMPTS):
        rng = np.random.default_rng([index, seed, attempt])
        try:
            data = _BUILDERS[character](rng).mapping(world_name(character, seed))
        except WorldError:
            continue
        if feasible(world_from_dict(data)):
            return data
    raise WorldError(f"no feasible {character} world for seed {seed} in {ATTEMPTS} attempts")


def generate(character: str, seed: int) -> World:
    """The world of ``character`` (one of :data:`CHARACTERS`) for ``seed``: the same world for
    the same pair, validated by :func:`~gpfrl_sim.khepera.world.world_from_dict`."""
    return world_from_dict(world_dict(character, seed), name=world_name(character, seed),
                           source=f"worldgen:{character}:{seed}")  # fmt: skip


def from_spec(spec: str) -> World:
    """A world by its spec: ``character:seed`` for a generated one (``cluttered:3``), else a
    shipped world's name or a world file (:func:`~gpfrl_sim.khepera.world.load_world`);
    WorldError naming the spec when there is none such."""
    if ":" in spec and "/" not in spec:
        character, _, seed = spec.partition(":")
        if character not in CHARACTERS:
            raise WorldError(f"{spec!r}: no world character {character!r} "
                             f"(one of {', '.join(CHARACTERS)})")  # fmt: skip
        if not seed.isdigit():
            raise WorldError(f"{spec!r}: the seed of a generated world is an integer >= 0, "
                             f"got {seed!r}")  # fmt: skip
        return generate(character, int(seed))
    return load_world(spec)


#: Run ``seed``'s random start poses are drawn from ``default_rng([START_STREAM, seed])``
#: (the benchmark's held-out runs and the gymnasium environment's episodes alike).
START_STREAM = 14


def start_generator(seed: int) -> np.random.Generator:
    """The generator of run ``seed``'s random start poses (for :func:`random_start`)."""
    return np.random.default_rng([START_STREAM, seed])


__all__ = ["CHARACTERS", "PASSAGE_MARGIN", "START_MARGIN", "START_STREAM", "FreeSpace",
           "feasible", "free_space", "from_spec", "generate", "random_start", "room_at_large",
           "start_generator", "world_dict", "world_name"]  # fmt: skip
