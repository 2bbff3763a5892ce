"""Scoring a Khepera III run for issue 14's goal: failure modes per minute and the goal itself,
from the run's trace (pose, contact and collision count at every control period). Pure: no
simulator, no ROS; ``tests/test_khepera_scoring.py`` checks it on synthetic paths.

**Windows.** Each minute is cut into four windows of :data:`WINDOW_S` (15 s). A window is, in
this order of precedence (the first that applies):

* ``pinned``: in contact at least half the window (:data:`PIN_CONTACT`) and staying within
  :data:`PIN_SPREAD` (0.1 m) of the window's mean position: pushing without progress;
* ``circling``: turning one way at least one full turn (the signed sum of heading changes
  >= 2 pi) while staying within :data:`CIRCLE_SPREAD` (0.2 m): on the spot or in small loops;
* ``rocking``: staying within :data:`ROCK_SPREAD` (0.15 m) while going back and forth: at least
  0.15 m of travel along the heading of which at least :data:`ROCK_BACK` (30 %) backwards, or
  at least half a turn of heading changes that cancel (the signed sum under 30 % of the
  total);
* ``parked``: staying within :data:`PARK_SPREAD` (0.1 m) otherwise: hardly moving;
* ``roaming``: none of those.

**Minutes.** A minute takes the failure mode that fills at least half of it (2 of its 4
windows; on a tie the one first in the list above); else the rules above applied to the whole
minute as one window (slow loops and creeping that stay within a small region for a minute,
though no 15 s of it makes a full turn); else it is ``roaming``. Besides, a minute
is ``scraping`` when the robot is in contact while moving (over :data:`SCRAPE_SPEED`, 1 cm/s)
for at least :data:`SCRAPE_S` (5 s) of it, and has a ``late collision`` when a collision
(a contact begun) falls in it after the first minute.

**The goal** (issue 14): the robot roams (no minute ``parked``, ``pinned``, ``circling`` or
``rocking``), its collisions per minute fall at least 3x from the first minute to the fifth
(the last, in a shorter run), or there are none in both, and no collision comes after the first
minute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

WINDOW_S = 15.0
MINUTE_S = 60.0
PIN_CONTACT = 0.5
PIN_SPREAD = 0.10
CIRCLE_SPREAD = 0.20
CIRCLE_TURN = 2.0 * math.pi
ROCK_SPREAD = 0.15
ROCK_TRAVEL = 0.15
ROCK_BACK = 0.3
ROCK_TURN = math.pi
ROCK_CANCEL = 0.3
PARK_SPREAD = 0.10
SCRAPE_SPEED = 0.01  # m/s
SCRAPE_S = 5.0
#: Window modes in order of precedence; the first four fail the goal.
FAILURES = ("pinned", "circling", "rocking", "parked")
MODES = (*FAILURES, "roaming")
#: What :func:`summarise` counts per minute: the failure modes, scraping, late collisions.
REPORTED = (*FAILURES, "scraping", "late_collision")


@dataclass(frozen=True)
class Trace:
    """A run sampled every ``period`` s: the pose after each control period (x, y m, yaw rad),
    whether the body touched an obstacle in it, and the collisions counted so far; ``start``
    is the pose before the first period."""

    period: float
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    yaw: NDArray[np.float64]
    contact: NDArray[np.bool_]
    collisions: NDArray[np.int64]
    start: tuple[float, float, float] = (math.nan, math.nan, math.nan)

    @classmethod
    def of(cls, period: float, poses: ArrayLike, contact: ArrayLike, collisions: ArrayLike,
           start: tuple[float, float, float] | None = None) -> Trace:  # fmt: skip
        """From an (n, 3) array of poses; ``start`` defaults to the first pose."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        first = tuple(float(v) for v in (start if start is not None else p[0]))
        return cls(period, p[:, 0].copy(), p[:, 1].copy(), p[:, 2].copy(),
                   np.asarray(contact, dtype=bool), np.asarray(collisions, dtype=np.int64),
                   first)  # type: ignore[arg-type]  # fmt: skip

    def __len__(self) -> int:
        return int(self.x.size)


@dataclass(frozen=True)
class WindowStats:
    """What a window's mode is decided on."""

    spread: float  # m, the largest distance from the window's mean position
    contact: float  # fraction of the window in contact
    travel_along: float  # m, |advance along the heading| summed
    backwards: float  # m of it backwards
    turn: float  # rad, |heading change| summed
    signed_turn: float  # rad


def window_stats(x: NDArray[np.float64], y: NDArray[np.float64], yaw: NDArray[np.float64],
                 contact: NDArray[np.bool_]) -> WindowStats:  # fmt: skip
    """The window's figures; the arrays hold the pose before the window first (n + 1 poses,
    n contact flags)."""
    dx, dy = np.diff(x), np.diff(y)
    along = dx * np.cos(yaw[:-1]) + dy * np.sin(yaw[:-1])
    dyaw = np.remainder(np.diff(yaw) + math.pi, 2 * math.pi) - math.pi
    xs, ys = x[1:], y[1:]
    spread = float(np.max(np.hypot(xs - xs.mean(), ys - ys.mean()))) if xs.size else 0.0
    return WindowStats(spread, float(np.mean(contact)) if contact.size else 0.0,
                       float(np.abs(along).sum()), float(-along[along < 0].sum()),
                       float(np.abs(dyaw).sum()), float(dyaw.sum()))  # fmt: skip


def window_mode(s: WindowStats) -> str:
    """The window's mode (module docstring)."""
    if s.contact >= PIN_CONTACT and s.spread < PIN_SPREAD:
        return "pinned"
    if abs(s.signed_turn) >= CIRCLE_TURN and s.spread < CIRCLE_SPREAD:
        return "circling"
    if s.spread < ROCK_SPREAD and (
        (s.travel_along >= ROCK_TRAVEL and s.backwards >= ROCK_BACK * s.travel_along)
        or (s.turn >= ROCK_TURN and abs(s.signed_turn) < ROCK_CANCEL * s.turn)
    ):
        return "rocking"
    if s.spread < PARK_SPREAD:
        return "parked"
    return "roaming"


@dataclass
class Minute:
    """One minute's score."""

    mode: str
    windows: list[str]
    collisions: int
    distance_m: float
    contact_s: float
    scraping_s: float
    scraping: bool
    late_collision: bool


@dataclass
class RunScore:
    """A run's score: its minutes, the goal's three parts and whether it passed."""

    minutes: list[Minute]
    collisions_per_minute: list[int]
    roams: bool
    fell_3x: bool
    no_late_collision: bool
    #: Where each collision began: time (s from the run's start), x, y (m), heading (degrees).
    collision_poses: list[tuple[float, float, float, float]] = field(default_factory=list)

    @property
    def collision_points(self) -> list[tuple[float, float]]:
        """Where each collision began: x, y (m)."""
        return [(x, y) for _, x, y, _ in self.collision_poses]

    @property
    def last_collision_s(self) -> float:
        """When the last collision began (s from the run's start; 0 when none)."""
        return float(self.collision_poses[-1][0]) if self.collision_poses else 0.0

    @property
    def passed(self) -> bool:
        return self.roams and self.fell_3x and self.no_late_collision

    def modes(self) -> dict[str, int]:
        """Minutes of each of :data:`REPORTED`."""
        out = {m: sum(minute.mode == m for minute in self.minutes) for m in FAILURES}
        out["scraping"] = sum(minute.scraping for minute in self.minutes)
        out["late_collision"] = sum(minute.late_collision for minute in self.minutes)
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "passed": self.passed, "roams": self.roams, "fell_3x": self.fell_3x,
            "no_late_collision": self.no_late_collision,
            "collisions_per_minute": self.collisions_per_minute,
            "last_collision_s": self.last_collision_s,
            "minute_modes": [m.mode for m in self.minutes],
            "minute_windows": [m.windows for m in self.minutes],
            "minute_distance_m": [round(m.distance_m, 3) for m in self.minutes],
            "minute_contact_s": [round(m.contact_s, 2) for m in self.minutes],
            "minute_scraping_s": [round(m.scraping_s, 2) for m in self.minutes],
            "modes": self.modes(),
            "collision_points": [[round(x, 3), round(y, 3)] for x, y in self.collision_points],
            "collision_poses": [[round(t, 2), round(x, 4), round(y, 4), round(h, 1)]
                                for t, x, y, h in self.collision_poses],
        }  # fmt: skip


def fell_3x(first: int, last: int) -> bool:
    """Collisions per minute fell at least 3x from ``first`` to ``last``, or none in both."""
    return (first == 0 and last == 0) or (first > 0 and first >= 3 * last)


def score(trace: Trace) -> RunScore:
    """Score a run (module docstring). Only whole minutes count (at least one is needed)."""
    per_window = round(WINDOW_S / trace.period)
    per_minute = round(MINUTE_S / trace.period)
    n_minutes = len(trace) // per_minute
    if n_minutes < 1:
        raise ValueError(f"a run of {len(trace) * trace.period:.1f} s has no whole minute")
    x = np.concatenate([[trace.start[0]], trace.x])
    y = np.concatenate([[trace.start[1]], trace.y])
    yaw = np.concatenate([[trace.start[2]], trace.yaw])
    if not np.isfinite(x[0]):
        x[0], y[0], yaw[0] = x[1], y[1], yaw[1]
    count = np.concatenate([[0], trace.collisions])
    began = np.nonzero(np.diff(count) > 0)[0]  # cycle indices where a collision began
    step = np.hypot(np.diff(x), np.diff(y))
    moving = step >= SCRAPE_SPEED * trace.period
    minutes: list[Minute] = []
    collisions: list[int] = []
    for m in range(n_minutes):
        a, b = m * per_minute, (m + 1) * per_minute
        windows = []
        for w in range(a, b, per_window):
            e = min(w + per_window, b)
            stats = window_stats(x[w:e + 1], y[w:e + 1], yaw[w:e + 1], trace.contact[w:e])
            windows.append(window_mode(stats))
        counts = {mode: windows.count(mode) for mode in FAILURES}
        need = math.ceil(len(windows) / 2)
        top = max(counts.values())
        mode = next((f for f in FAILURES if counts[f] >= need and counts[f] == top), "roaming")
        if mode == "roaming":  # the whole minute as one window
            mode = window_mode(window_stats(x[a:b + 1], y[a:b + 1], yaw[a:b + 1],
                                            trace.contact[a:b]))  # fmt: skip
        c = int(count[b] - count[a])
        collisions.append(c)
        scrape_s = float(np.sum(trace.contact[a:b] & moving[a:b])) * trace.period
        minutes.append(Minute(mode, windows, c, float(step[a:b].sum()),
                              float(np.sum(trace.contact[a:b])) * trace.period, scrape_s,
                              scrape_s >= SCRAPE_S, m >= 1 and c > 0))  # fmt: skip
    end = min(5, n_minutes) - 1
    return RunScore(
        minutes, collisions,
        roams=all(mm.mode == "roaming" for mm in minutes),
        fell_3x=fell_3x(collisions[0], collisions[end]),
        no_late_collision=sum(collisions[1:]) == 0,
        collision_poses=[((i + 1) * trace.period, float(trace.x[i]), float(trace.y[i]),
                          math.degrees(float(trace.yaw[i]))) for i in began],
    )  # fmt: skip


def summarise(runs: list[dict[str, Any]], examples: int = 3) -> dict[str, Any]:
    """Figures over runs (each a :meth:`RunScore.to_dict` with its ``seed``): the goal's pass
    fraction and count, collisions per minute, the last collision, minutes of each failure
    mode per minute run and the runs with any, with up to ``examples`` example seeds each."""
    n = len(runs)
    if n == 0:
        return {"runs": 0}
    total_minutes = sum(len(r["minute_modes"]) for r in runs)
    modes: dict[str, Any] = {}
    for mode in REPORTED:
        with_mode = [r for r in runs if r["modes"][mode] > 0]
        minutes = sum(r["modes"][mode] for r in runs)
        modes[mode] = {"minutes": minutes, "per_minute": round(minutes / total_minutes, 3),
                       "runs": len(with_mode),
                       "example_seeds": [r["seed"] for r in with_mode[:examples]]}  # fmt: skip
    cpm = np.array([r["collisions_per_minute"] for r in runs], dtype=float)
    passed = [r for r in runs if r["passed"]]
    return {
        "runs": n, "passed": len(passed), "pass_fraction": round(len(passed) / n, 3),
        "roams": sum(r["roams"] for r in runs), "fell_3x": sum(r["fell_3x"] for r in runs),
        "no_late_collision": sum(r["no_late_collision"] for r in runs),
        "passing_seeds": [r["seed"] for r in passed[:examples]],
        "failing_seeds": [r["seed"] for r in runs if not r["passed"]][:examples],
        "collisions_per_minute_mean": [round(float(v), 2) for v in cpm.mean(axis=0)],
        "collisions_per_minute_all": round(float(cpm.mean()), 2),
        "last_collision_s_mean": round(float(np.mean([r["last_collision_s"] for r in runs])), 1),
        "last_collision_s_max": round(float(np.max([r["last_collision_s"] for r in runs])), 1),
        "modes": modes,
    }  # fmt: skip


__all__ = ["FAILURES", "MODES", "REPORTED", "RunScore", "Trace", "fell_3x", "score", "summarise",
           "window_mode", "window_stats"]  # fmt: skip
