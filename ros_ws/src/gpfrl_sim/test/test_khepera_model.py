"""The simulated Khepera III without ROS: worlds, kinematics, collisions, sensors, protocol."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gpfrl_sim.khepera.protocol_server import ERROR_REPLY, ProtocolServer
from gpfrl_sim.khepera.robot_sim import COLLISION_RADIUS, KheperaSim, KheperaSimParams
from gpfrl_sim.khepera.world import (
    WorldError,
    load_world,
    ray_distance,
    shipped_worlds,
    world_from_dict,
)
from khepera3.robot import IR_POSES, IR_RESPONSE, ir_noise_sd, ir_reading

RADIUS = COLLISION_RADIUS
assert 0.065 <= RADIUS < 0.068
FRONT_LEFT = 3  # sensor index, heading +13.3 deg


def wall_world(wall_x: float = 0.5, yaw_deg: float = 0.0, **extra: object):
    """A pen with its right-hand wall at x = ``wall_x``, the robot at the origin."""
    return world_from_dict({"bounds": [-1.0, -1.0, wall_x, 1.0],
                            "start": {"x": 0.0, "y": 0.0, "yaw": yaw_deg}, **extra})  # fmt: skip


def facing_wall(wall_x: float, **params: object) -> KheperaSim:
    """The robot turned so that the front-left sensor faces the wall head on."""
    yaw = -math.degrees(IR_POSES[FRONT_LEFT].heading)
    return KheperaSim(wall_world(wall_x, yaw), KheperaSimParams(**params), seed=3)


def sensor_distance(sim: KheperaSim, wall_x: float, index: int = FRONT_LEFT) -> float:
    p = IR_POSES[index]
    c, s = math.cos(sim.pose[2]), math.sin(sim.pose[2])
    return wall_x - (sim.pose[0] + c * p.x - s * p.y)


# --- worlds ---------------------------------------------------------------------------------


def test_shipped_worlds_load_and_the_robot_fits_at_the_start() -> None:
    names = shipped_worlds()
    assert {"arena", "empty", "corridor"} <= set(names)
    for name in names:
        world = load_world(name)
        assert world.segments.shape[1] == 4 and world.circles.shape[1] == 3
        assert world.clearance(*world.start[:2]) >= RADIUS, name
        KheperaSim(world)  # would raise if the body overlapped an obstacle


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"boxs": []}, r"world\.boxs: unknown key"),
        ({"boxes": [{"center": [0, 0], "size": [0.1, -1]}]}, r"boxes\[0\]\.size: must be 2 num"),
        ({"cylinders": [{"center": [0, 0]}]}, r"cylinders\[0\]\.radius: missing"),
        ({"walls": [{"from": [0, 0], "to": [0, 0]}]}, r"walls\[0\]: from and to are the same"),
        ({"bounds": [1, 1, 0, 0]}, r"bounds: must be \[xmin"),
        ({"start": {"x": "a"}}, r"start\.x: must be a finite number"),
        ({"ground_patches": [{"center": [0, 0], "reading": 1}]}, r"needs either size"),
    ],
)  # fmt: skip
def test_world_errors_name_the_key(data: dict, message: str) -> None:
    with pytest.raises(WorldError, match=message):
        world_from_dict(data)


def test_world_file_errors(tmp_path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("boxes: [{center: [0, 0], size: [1]}]\n")
    with pytest.raises(WorldError, match=r"bad\.yaml: boxes\[0\]\.size"):
        load_world(bad)
    with pytest.raises(WorldError, match="no shipped world 'nowhere'"):
        load_world("nowhere")
    with pytest.raises(ValueError, match="overlaps an obstacle"):
        KheperaSim(world_from_dict({"cylinders": [{"center": [0.05, 0], "radius": 0.05}]}))


def test_rays_hit_segments_and_circles_at_the_right_distance() -> None:
    world = world_from_dict({"walls": [{"from": [1, -1], "to": [1, 1]}],
                             "cylinders": [{"center": [0, 2], "radius": 0.5}]})  # fmt: skip
    s, c = world.segments, world.circles
    assert ray_distance(0.0, 0.0, 1.0, 0.0, s, c, 5.0) == pytest.approx(1.0)
    d = math.sqrt(0.5)
    assert ray_distance(0.0, 0.0, d, d, s, c, 5.0) == pytest.approx(math.sqrt(2))
    assert ray_distance(0.0, 0.0, 0.0, 1.0, s, c, 5.0) == pytest.approx(1.5)
    assert ray_distance(0.0, 0.0, -1.0, 0.0, s, c, 5.0) == math.inf
    assert ray_distance(0.0, 0.0, 1.0, 0.0, s, c, 0.5) == math.inf  # beyond the range


# --- motion --------------------------------------------------------------------------------


def test_speed_units_20000_for_one_second_is_139_mm() -> None:
    sim = KheperaSim(load_world("empty"), KheperaSimParams(noise=False))
    sim.set_speeds(20000, 20000)
    sim.advance(1.0, 0.02)
    assert sim.pose[0] == pytest.approx(20000 / 144.01 / 1000.0, rel=1e-9)  # 0.1389 m
    assert sim.pose[1] == pytest.approx(0.0, abs=1e-12)
    # 2764 pulses per turn of a 41 mm wheel
    assert sim.encoder_counts() == (round(0.13888 / (math.pi * 0.041) * 2764),) * 2
    v3 = KheperaSim(load_world("empty"), KheperaSimParams(firmware_version=3))
    v3.set_speeds(21872, 21872)
    v3.advance(1.0, 0.02)
    assert v3.pose[0] == pytest.approx(0.1, rel=1e-9)  # 218.72 units per mm/s


def test_turning_on_the_spot_and_arcs() -> None:
    sim = KheperaSim(load_world("empty"), KheperaSimParams(noise=False))
    v = 0.05  # m/s per wheel
    units = v * 144010.0
    sim.set_speeds(-units, units)
    duration = math.pi / 2 * 0.08841 / 2 / v  # a quarter turn counter-clockwise
    sim.advance(duration, duration / 50)
    assert sim.pose[2] == pytest.approx(math.pi / 2, abs=1e-9)
    assert np.hypot(*sim.pose[:2]) == pytest.approx(0.0, abs=1e-12)
    sim.set_speeds(48000 * 10, 48000 * 10)  # limited to 48000
    assert sim.wheel_speeds() == (48000, 48000)


def test_collisions_stop_at_the_wall_and_never_pass_through() -> None:
    sim = KheperaSim(wall_world(0.5), KheperaSimParams(noise=False))
    sim.set_speeds(40000, 40000)  # 278 mm/s
    xs = []
    for _ in range(200):  # 4 s: far enough to cross the wall twice over
        sim.step(0.02)
        xs.append(sim.pose[0])
    assert max(xs) <= 0.5 - RADIUS + 1e-9
    assert xs[-1] == pytest.approx(0.5 - RADIUS, abs=1e-6)  # touching
    assert sim.collisions == 1 and sim.in_contact
    # the wheels stall with the body: E reports no motion, R counts only the way to the wall
    assert sim.wheel_speeds() == (0, 0)
    to_wall = (0.5 - RADIUS) / (math.pi * 0.041) * 2764
    assert sim.encoder_counts()[0] == pytest.approx(to_wall, abs=2)
    sim.set_speeds(-20000, -20000)  # backing off is free
    sim.step(0.1)
    assert sim.wheel_speeds() == (-20000, -20000)
    slipping = KheperaSim(wall_world(0.5), KheperaSimParams(noise=False, wheels_slip=True))
    slipping.set_speeds(40000, 40000)
    slipping.advance(4.0, 0.02)
    # with wheels_slip the encoders count the commanded motion while the body stays
    assert slipping.wheel_speeds() == (40000, 40000)
    assert slipping.encoder_counts()[0] > 4 * 0.27 / (math.pi * 0.041) * 2764
    assert sim.pose[0] < 0.5 - RADIUS - 0.01 and not sim.in_contact
    sim.set_speeds(20000, 20000)
    sim.advance(1.0, 0.02)
    assert sim.collisions == 2
    # a huge step cannot tunnel through a thin wall or a cylinder either
    thin = KheperaSim(
        world_from_dict(
            {
                "walls": [{"from": [0.2, -1], "to": [0.2, 1]}],
                "cylinders": [{"center": [-0.3, 0], "radius": 0.01}],
            }
        )
    )
    thin.set_speeds(48000, 48000)
    thin.step(5.0)
    assert thin.pose[0] == pytest.approx(0.2 - RADIUS, abs=1e-6)
    thin.set_speeds(-48000, -48000)
    thin.step(5.0)
    assert thin.pose[0] == pytest.approx(-0.3 + 0.01 + RADIUS, abs=1e-6)


# --- sensors -------------------------------------------------------------------------------


def test_ir_follows_the_response_table_head_on() -> None:
    wall = 0.3
    sim = facing_wall(wall, noise=False)
    sim.set_speeds(10000, 10000)
    seen = []
    while not sim.in_contact:
        d = sensor_distance(sim, wall)
        reading = sim.sense()[FRONT_LEFT]
        assert reading == round(min(ir_reading(d), 4095)), d
        seen.append((d, reading))
        sim.step(0.02)
    distances, readings = np.array(seen).T
    assert distances[0] > 0.15 and distances[-1] < 0.005
    assert np.all(np.diff(readings) >= 0)  # rise as the wall comes closer
    assert readings[0] < 30 and readings[-1] > 3900


def test_ir_noise_has_the_tables_sd() -> None:
    wall = 0.3
    sim = facing_wall(wall)
    d = 0.027  # the table's row at 27 mm: 1426, sd 0.2336 x 1426
    sim.pose[0] += sensor_distance(sim, wall) - d
    assert sensor_distance(sim, wall) == pytest.approx(d)
    samples = np.array([sim.sense()[FRONT_LEFT] for _ in range(4000)], dtype=float)
    assert samples.mean() == pytest.approx(ir_reading(d), rel=0.02)
    assert samples.std() == pytest.approx(ir_noise_sd(d), rel=0.05)
    assert IR_RESPONSE[6, 1] == 1426


def test_ring_sensors_see_obstacles_on_their_side_and_ground_sensors_the_floor() -> None:
    world = world_from_dict({"bounds": [-1, -1, 1, 1],
                             "cylinders": [{"center": [0.0, 0.11], "radius": 0.02}],
                             "floor": {"reading": 1500, "noise": 0.0},
                             "ground_patches": [{"center": [0.06, -0.01], "size": [0.02, 0.01],
                                                 "reading": 300}]})  # fmt: skip
    sim = KheperaSim(world, KheperaSimParams(noise=False))
    readings = sim.sense()
    assert readings[1] > 500  # left 90 faces the cylinder
    assert readings[6] < 20 and readings[3] < readings[1]
    assert (readings[9], readings[10]) == (300, 1500)  # ground-right on the patch, left not


@pytest.mark.parametrize("angle_deg", [20.0, 45.0, 70.0, 90.0])
def test_a_body_meeting_a_wall_at_an_angle_slides_along_it(angle_deg: float) -> None:
    """Driving into the wall at x = 0.5 at ``angle_deg`` from it: the body touches and then
    glides along it by the motion's part along the wall less friction (0.3 x the part into
    it), never passing through; head on (90 deg) it stalls, as before sliding."""
    a = math.radians(angle_deg)
    world = world_from_dict({"bounds": [-1.0, -1.0, 0.5, 1.0],
                             "start": {"x": 0.5 - RADIUS - 0.001, "y": 0.0,
                                       "yaw": 90.0 - angle_deg}})  # fmt: skip
    sim = KheperaSim(world, KheperaSimParams(noise=False))
    stuck = KheperaSim(world, KheperaSimParams(noise=False, contact_friction=-1.0))
    for robot in (sim, stuck):
        robot.set_speeds(20000, 20000)  # 139 mm/s straight on
        robot.advance(1.0, 0.02)
    v = 20000 / 144.01 / 1000  # m/s
    along, into = v * math.cos(a), v * math.sin(a)
    expected = max(0.0, along - 0.3 * into) * 1.0  # m in the second
    assert sim.pose[0] <= 0.5 - RADIUS + 1e-9 and sim.in_contact
    assert sim.pose[1] == pytest.approx(expected, abs=0.01)
    assert abs(stuck.pose[1]) <= 0.001 / math.tan(a) + 1e-4  # stopped dead at the touch
    assert sim.collisions == 1
    # the wheels report the motion made along the heading (the slide's part of it)
    reported = sum(sim.wheel_speeds()) / 2 / 144.01 / 1000
    assert reported == pytest.approx(expected * math.cos(a), abs=0.003)


def test_braitenberg_turns_away_and_stops() -> None:
    world = world_from_dict({"bounds": [-1, -1, 1, 1],
                             "walls": [{"from": [-0.5, 0.1], "to": [0.5, 0.1]}]})  # fmt: skip
    sim = KheperaSim(world, KheperaSimParams(noise=False))
    sim.set_braitenberg(0)
    sim.step(0.02)
    left, right = sim.wheel_speeds()
    assert left > right  # a wall on the left: turn right (clockwise)
    sim.advance(1.0, 0.02)
    assert sim.pose[2] < -0.05 and sim.collisions == 0  # turned away, no contact
    sim.set_braitenberg(2)
    assert sim.wheel_speeds() == (0, 0)
    with pytest.raises(ValueError):
        sim.set_braitenberg(3)


# --- protocol ------------------------------------------------------------------------------


def test_the_server_runs_the_shared_robot_side_parser() -> None:
    """The rules (and the property tests) of khepera3.protocol.parse_command are the
    simulator's: type prefixes, floats rounded, ranges; anything else gets ``$``."""
    sim = KheperaSim(load_world("empty"), KheperaSimParams(noise=False))
    server = ProtocolServer(sim)
    assert server.feed(b"D,l20000,d-300\n") == [b"d\r\n"]
    assert sim.wheel_speeds() == (20000, -300)
    assert server.feed(b"D,f1.5,f-2\nE\n") == [b"d\r\n", b"e,2,-2\r\n"]


@pytest.mark.parametrize(
    "line",
    [b"X", b"n", b"NN", b"D,1", b"D,1,2,3", b"D,a,b", b"D,d40000,0", b"D,fnan,0", b"D,,",
     b"D,48001,0", b"A,3", b"A", b"N,1", b"B,0", b"\xff", b""],
)  # fmt: skip
def test_unknown_or_malformed_commands_get_the_error_reply(line: bytes) -> None:
    sim = KheperaSim(load_world("empty"))
    server = ProtocolServer(sim)
    assert server.handle(line) == ERROR_REPLY == b"$\r\n"
    assert server.errors == 1 and sim.wheel_speeds() == (0, 0)


def test_replies_and_line_framing() -> None:
    sim = KheperaSim(load_world("empty"), KheperaSimParams(noise=False))
    server = ProtocolServer(sim, version=2, revision=7)
    replies = server.feed(b"B\r\nD,l20000,l")
    assert replies == [b"b,2,7\r\n"]  # the second command is not complete yet
    assert server.feed(b"-20000\rE\n") == [b"d\r\n", b"e,20000,-20000\r\n"]
    sim.step(0.5)
    n = server.feed(b"N\n")[0]
    assert n.endswith(b"\r\n")
    fields = n[:-2].decode().split(",")
    assert fields[0] == "n" and len(fields) == 13 and fields[-1] == "500"
    assert all(0 <= int(v) <= 4095 for v in fields[1:12])
    (r,) = server.feed(b"R\n")
    left, right = (int(v) for v in r[2:-2].split(b","))
    assert left == -right > 0
    assert server.feed(b"A,0\nA,2\nE\n") == [b"a\r\n", b"a\r\n", b"e,0,0\r\n"]
    assert server.feed(b"O\n")[0].startswith(b"o,")
    assert server.feed(b"Q" * 300) == [ERROR_REPLY]  # no terminator for too long
