"""The Khepera benchmark's scoring (benchmarks.khepera_scoring) on synthetic paths: each failure
mode is recognised for what it is, a clean roam passes the goal, and the goal's parts hold as
issue 14 words them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks import khepera_scoring as scoring

PERIOD = 0.05
N = round(5 * 60 / PERIOD)  # five minutes of control periods
T = np.arange(1, N + 1) * PERIOD


def trace(x, y, yaw, contact=None, collisions=None) -> scoring.Trace:
    x, y, yaw = (np.broadcast_to(np.asarray(v, dtype=float), (N,)) for v in (x, y, yaw))
    contact = np.zeros(N, bool) if contact is None else np.broadcast_to(contact, (N,))
    collisions = np.zeros(N, int) if collisions is None else collisions
    start = (float(x[0]), float(y[0]), float(yaw[0]))
    return scoring.Trace.of(PERIOD, np.column_stack([x, y, yaw]), contact, collisions, start)


def roam(moving: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Round a 1 m x 1 m square at 0.1 m/s, turning at the corners: a clean roam (standing
    still where ``moving`` is False)."""
    go = np.ones(N, bool) if moving is None else moving
    s = np.mod(0.1 * PERIOD * np.cumsum(go), 4.0)
    side = np.floor(s).astype(int)
    u = s - side
    x = np.choose(side, [u, np.ones_like(u), 1 - u, np.zeros_like(u)])
    y = np.choose(side, [np.zeros_like(u), u, np.ones_like(u), 1 - u])
    yaw = side * math.pi / 2
    return x, y, np.remainder(yaw + math.pi, 2 * math.pi) - math.pi


def collisions_at(*seconds: float) -> np.ndarray:
    return np.searchsorted(np.sort(seconds), T, side="right").astype(int)


def test_a_clean_roam_passes() -> None:
    x, y, yaw = roam()
    s = scoring.score(trace(x, y, yaw))
    assert [m.mode for m in s.minutes] == ["roaming"] * 5
    assert s.passed and s.roams and s.fell_3x and s.no_late_collision
    assert s.collisions_per_minute == [0] * 5 and s.last_collision_s == 0.0
    assert s.minutes[0].distance_m == pytest.approx(6.0, abs=0.01)


def test_a_roam_with_early_collisions_only_passes() -> None:
    x, y, yaw = roam()
    s = scoring.score(trace(x, y, yaw, collisions=collisions_at(5.0, 20.0, 41.0)))
    assert s.collisions_per_minute == [3, 0, 0, 0, 0]
    assert s.last_collision_s == pytest.approx(41.0)
    assert s.passed
    assert len(s.collision_points) == 3
    # where each began: the time, the place and the heading there (for khepera_contacts)
    times = [t for t, *_ in s.collision_poses]
    assert times == pytest.approx([5.0, 20.0, 41.0], abs=0.05)
    for (t, px, py, heading), (cx, cy) in zip(s.collision_poses, s.collision_points, strict=True):
        i = round(t / PERIOD) - 1
        assert (px, py) == (cx, cy) == pytest.approx((x[i], y[i]))
        assert heading == pytest.approx(math.degrees(yaw[i]))
    assert s.to_dict()["collision_poses"][0][0] == pytest.approx(5.0, abs=0.05)


def test_a_late_collision_fails_the_goal() -> None:
    x, y, yaw = roam()
    s = scoring.score(trace(x, y, yaw, collisions=collisions_at(5.0, 20.0, 41.0, 150.0)))
    assert s.collisions_per_minute == [3, 0, 1, 0, 0]
    assert s.modes()["late_collision"] == 1 and s.minutes[2].late_collision
    assert s.fell_3x and not s.no_late_collision and not s.passed
    assert s.last_collision_s == pytest.approx(150.0)


def test_turning_on_the_spot_is_circling() -> None:
    s = scoring.score(trace(0.3, 0.2, np.remainder(1.0 * T + math.pi, 2 * math.pi) - math.pi))
    assert [m.mode for m in s.minutes] == ["circling"] * 5
    assert not s.roams and not s.passed
    assert s.fell_3x and s.no_late_collision  # no collision: only the roaming part fails


def test_small_loops_are_circling() -> None:
    w = 0.05 / 0.1  # 0.05 m/s round a circle of 0.1 m radius
    x, y = 0.1 * np.cos(w * T), 0.1 * np.sin(w * T)
    yaw = np.remainder(w * T + math.pi / 2 + math.pi, 2 * math.pi) - math.pi
    s = scoring.score(trace(x, y, yaw))
    assert s.modes()["circling"] == 5


def test_slow_loops_that_stay_put_are_circling() -> None:
    """Loops of 0.12 m radius at 3 cm/s: under a full turn in any 15 s, yet the robot never
    leaves a 25 cm patch in a minute."""
    w = 0.03 / 0.12
    x, y = 0.12 * np.cos(w * T), 0.12 * np.sin(w * T)
    yaw = np.remainder(w * T + math.pi / 2 + math.pi, 2 * math.pi) - math.pi
    s = scoring.score(trace(x, y, yaw))
    assert all(m.windows == ["roaming"] * 4 for m in s.minutes)
    assert [m.mode for m in s.minutes] == ["circling"] * 5 and not s.passed


def test_pushing_against_an_obstacle_is_pinned() -> None:
    """Pinned from 20 s on: one collision in the first minute, so collisions 'fall 3x', yet
    the run fails: the robot does not roam."""
    x, y, yaw = roam()
    stuck = T >= 20.0
    x, y = np.where(stuck, x[T < 20.0][-1], x), np.where(stuck, y[T < 20.0][-1], y)
    yaw = np.where(stuck, yaw[T < 20.0][-1], yaw)
    s = scoring.score(trace(x, y, yaw, contact=stuck, collisions=collisions_at(20.0)))
    assert [m.mode for m in s.minutes] == ["pinned"] * 5
    assert s.fell_3x and s.no_late_collision and not s.roams and not s.passed


def test_standing_still_is_parked() -> None:
    s = scoring.score(trace(0.1, 0.1, 0.5))
    assert [m.mode for m in s.minutes] == ["parked"] * 5 and not s.passed


def test_back_and_forth_is_rocking() -> None:
    x = 0.04 * np.sin(2 * math.pi * T / 2.0)  # 4 cm forward and back every 2 s, facing +x
    s = scoring.score(trace(x, 0.0, 0.0))
    assert [m.mode for m in s.minutes] == ["rocking"] * 5 and not s.passed
    wiggle = 0.6 * np.sin(2 * math.pi * T / 3.0)  # heading swinging +-0.6 rad on the spot
    assert scoring.score(trace(0.0, 0.0, wiggle)).modes()["rocking"] == 5


def test_sliding_along_a_wall_is_scraping_but_still_roaming() -> None:
    x, y, yaw = roam()
    along_wall = (T % 60.0) < 10.0  # 10 s of every minute in contact while moving
    s = scoring.score(trace(x, y, yaw, contact=along_wall, collisions=collisions_at(1.0)))
    assert s.modes()["scraping"] == 5 and s.roams
    assert s.minutes[0].scraping_s == pytest.approx(10.0, abs=0.1)


def test_a_minute_takes_a_mode_only_when_it_fills_half_of_it() -> None:
    """15 s parked in every minute is not a parked minute; 30 s is."""
    for parked_s, expected in ((15.0, "roaming"), (30.0, "parked")):
        hold = (np.arange(N) % 1200) < round(parked_s / PERIOD)
        modes = [m.mode for m in scoring.score(trace(*roam(~hold))).minutes]
        assert modes == [expected] * 5, (parked_s, modes)


@pytest.mark.parametrize(("first", "last", "fell"),
                         [(0, 0, True), (3, 1, True), (6, 0, True), (2, 1, False),
                          (0, 1, False), (1, 1, False)])  # fmt: skip
def test_fell_3x(first: int, last: int, fell: bool) -> None:
    assert scoring.fell_3x(first, last) is fell


def test_summarise_counts_modes_per_minute_with_example_seeds() -> None:
    x, y, yaw = roam()
    good = scoring.score(trace(x, y, yaw)).to_dict()
    parked = scoring.score(trace(0.1, 0.1, 0.5)).to_dict()
    runs = [{**good, "seed": 1000}, {**parked, "seed": 1001}, {**good, "seed": 1002}]
    s = scoring.summarise(runs)
    assert (s["runs"], s["passed"], s["pass_fraction"]) == (3, 2, 0.667)
    assert s["passing_seeds"] == [1000, 1002] and s["failing_seeds"] == [1001]
    assert s["modes"]["parked"] == {"minutes": 5, "per_minute": 0.333, "runs": 1,
                                    "example_seeds": [1001]}  # fmt: skip
    assert s["modes"]["pinned"]["runs"] == 0


def test_a_run_shorter_than_a_minute_is_refused() -> None:
    with pytest.raises(ValueError, match="no whole minute"):
        scoring.score(scoring.Trace.of(PERIOD, np.zeros((100, 3)), np.zeros(100, bool),
                                       np.zeros(100, int)))  # fmt: skip
