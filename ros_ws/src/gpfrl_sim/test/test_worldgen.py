"""The world generator (gpfrl_sim.khepera.worldgen): every character gives valid, feasible,
reproducible worlds that a robot can start in, the characters differ as documented, and random
start poses keep their clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from gpfrl_sim.khepera import worldgen
from gpfrl_sim.khepera.robot_sim import COLLISION_RADIUS, KheperaSim
from gpfrl_sim.khepera.world import WorldError, load_world, world_from_dict

SEEDS = [*range(0, 12), *range(1000, 1008)]  # tuning and evaluation seeds alike
NEED = COLLISION_RADIUS + worldgen.START_MARGIN


def obstacles(world) -> int:
    """Obstacles apart from the pen: boxes (4 segments each) and cylinders."""
    return (len(world.segments) - 4) // 4 + len(world.circles)


@pytest.mark.parametrize("character", worldgen.CHARACTERS)
def test_each_character_gives_valid_feasible_worlds(character: str) -> None:
    for seed in SEEDS:
        world = worldgen.generate(character, seed)
        assert world.name == f"{character}_{seed}"
        assert world.segments.shape[1] == 4 and len(world.segments) >= 4
        # the start is clear of every obstacle by the body and the margin, the robot fits
        assert world.clearance(*world.start[:2]) >= NEED, (character, seed)
        KheperaSim(world, seed=seed)
        # enough free space, reachable from the start
        space = worldgen.free_space(world)
        assert space.area >= max(worldgen.MIN_FREE_AREA,
                                 worldgen.MIN_FREE_FRACTION * space.pen_area)  # fmt: skip
        # a pen of about the arena's size
        x0, y0, x1, y1 = worldgen._extent(world)
        assert 1.2 - 1e-9 <= x1 - x0 <= 2.0 + 1e-9 and 1.0 - 1e-9 <= y1 - y0 <= 2.0 + 1e-9


@pytest.mark.parametrize("character", worldgen.CHARACTERS)
def test_a_seed_gives_the_same_world_and_seeds_differ(character: str) -> None:
    a, b = worldgen.generate(character, 1003), worldgen.generate(character, 1003)
    np.testing.assert_array_equal(a.segments, b.segments)
    np.testing.assert_array_equal(a.circles, b.circles)
    assert a.start == b.start
    assert worldgen.world_dict(character, 1003) == worldgen.world_dict(character, 1003)
    c = worldgen.generate(character, 1004)
    assert a.start != c.start or a.segments.shape != c.segments.shape or not np.array_equal(
        a.segments, c.segments)  # fmt: skip


def test_the_characters_differ_as_documented() -> None:
    seeds = range(1000, 1010)
    count = {c: np.mean([obstacles(worldgen.generate(c, s)) for s in seeds])
             for c in worldgen.CHARACTERS}  # fmt: skip
    assert count["cluttered"] >= 10 > count["open"]
    for s in seeds:
        # open: few thin obstacles (poles of <= 2.5 cm radius, boards <= 2 cm thick)
        d = worldgen.world_dict("open", s)
        assert len(d["boxes"]) + len(d["cylinders"]) <= 5
        assert all(min(b["size"]) <= 0.02 for b in d["boxes"])
        assert all(c["radius"] <= 0.025 for c in d["cylinders"])
        # narrow: corridors of 0.35 m at most (the corners aside, the robot's centre is never
        # more than half of that from a wall)
        narrow = worldgen.free_space(worldgen.generate("narrow", s))
        assert np.quantile(narrow.clearance[narrow.region], 0.95) <= 0.35 / 2 + 0.005
        # dead ends: a U-trap is three boards; concave: a V is two
        assert len(worldgen.world_dict("dead_ends", s)["boxes"]) >= 3
        assert len(worldgen.world_dict("concave", s)["boxes"]) >= 2
    # the open worlds have room far from everything, the narrow ones none
    open_space = worldgen.free_space(worldgen.generate("open", 1000))
    assert open_space.clearance[open_space.region].max() > 0.3
    # the same seed in two characters: different worlds
    worlds = [worldgen.generate(c, 1000) for c in worldgen.CHARACTERS]
    shapes = {(w.segments.shape, w.circles.shape, w.start) for w in worlds}
    assert len(shapes) == len(worlds)


def test_random_starts_keep_their_clearance_and_reach_the_start() -> None:
    for character in worldgen.CHARACTERS:
        world = worldgen.generate(character, 1001)
        space = worldgen.free_space(world)
        rng = np.random.default_rng(5)
        poses = [worldgen.random_start(world, rng, space=space) for _ in range(50)]
        for x, y, yaw in poses:
            assert world.clearance(x, y) >= NEED
            assert -math.pi <= yaw < math.pi
            i = round((y - space.ys[0]) / worldgen.CELL)
            j = round((x - space.xs[0]) / worldgen.CELL)
            assert space.region[i, j], (character, x, y)  # in the start's free space
            KheperaSim(world).reset((x, y, yaw))
        assert len({(round(x, 3), round(y, 3)) for x, y, _ in poses}) > 40  # spread out
        again = np.random.default_rng(5)
        assert worldgen.random_start(world, again, space=space) == poses[0]  # reproducible


def test_random_starts_are_in_the_room_at_large_not_in_a_pocket_behind_a_narrow_gap() -> None:
    # a pen 1.2 m x 0.8 m (bounds +-0.6, +-0.4); a wall at x = 0.3 closes off a pocket on the
    # right but for a 0.15 m gap: the body (0.135 m) fits through it, with 2 cm a side not
    wall = 0.4 - 0.075  # each part's length from a pen wall to the gap
    boxes = [{"center": [0.3, y], "size": [0.02, wall], "yaw": 0.0}
             for y in (0.4 - wall / 2, -0.4 + wall / 2)]  # fmt: skip
    world = world_from_dict({"name": "pocket", "bounds": [-0.6, -0.4, 0.6, 0.4], "boxes": boxes,
                             "start": {"x": -0.3, "y": 0.0, "yaw": 0.0}})  # fmt: skip
    space = worldgen.free_space(world)
    assert space.region[:, space.xs > 0.35].any()  # the pocket is in the body's free space
    room = worldgen.room_at_large(space, COLLISION_RADIUS + worldgen.PASSAGE_MARGIN)
    assert room[:, space.xs < 0.25].any() and not room[:, space.xs > 0.31].any()
    before = [worldgen.random_start(world, worldgen.start_generator(k), space=space,
                                    passage=0.0) for k in range(60)]  # fmt: skip
    now = [worldgen.random_start(world, worldgen.start_generator(k), space=space)
           for k in range(60)]  # fmt: skip
    assert any(x > 0.3 for x, _, _ in before)  # before: some starts in the pocket
    assert all(x < 0.3 for x, _, _ in now)
    # a start that was never in the pocket is drawn as before (the same run as before)
    kept = [b == n for b, n in zip(before, now, strict=True) if b[0] < 0.3]
    assert kept and all(kept)
    with pytest.raises(WorldError, match="room at large"):  # nowhere wide enough
        worldgen.random_start(world, np.random.default_rng(0), space=space, passage=0.5)


def test_random_starts_in_a_shipped_world() -> None:
    world = load_world("arena")
    rng = np.random.default_rng(0)
    for _ in range(20):
        x, y, _ = worldgen.random_start(world, rng)
        assert world.clearance(x, y) >= NEED and abs(x) < 0.6 and abs(y) < 0.5


def test_a_generated_world_round_trips_as_a_world_file(tmp_path) -> None:
    data = worldgen.world_dict("dead_ends", 1002)
    path = tmp_path / "dead_ends_1002.yaml"
    path.write_text(yaml.safe_dump(data))
    loaded, made = load_world(path), worldgen.generate("dead_ends", 1002)
    np.testing.assert_allclose(loaded.segments, made.segments)
    assert loaded.start == made.start


def test_bad_requests_are_refused() -> None:
    with pytest.raises(WorldError, match="unknown world character 'maze'"):
        worldgen.generate("maze", 0)
    with pytest.raises(WorldError, match="seed must be >= 0"):
        worldgen.generate("open", -1)


def test_a_world_spec_names_a_generated_or_a_shipped_world() -> None:
    spec, generated = worldgen.from_spec("cluttered:3"), worldgen.generate("cluttered", 3)
    assert spec.name == generated.name
    np.testing.assert_array_equal(spec.segments, generated.segments)
    assert worldgen.from_spec("arena").name == "arena"
    for bad, why in (("rooms:3", "no world character 'rooms'"), ("open:-1", "integer >= 0"),
                     ("open:x", "integer >= 0"), ("nowhere", "nowhere")):  # fmt: skip
        with pytest.raises(WorldError, match=why):
            worldgen.from_spec(bad)
    a, b = worldgen.start_generator(1000), worldgen.start_generator(1000)
    assert a.random() == b.random() != worldgen.start_generator(1001).random()
