"""The tasks around the learner: eq. 6.3 clustering, rewards, wheel speeds, the cart-pole and
DC-motor tasks through the task interface, the runner's trial choreography, task files."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gpfrl_core import GPFRL, cartpole_limits
from gpfrl_core.runner import Runner
from gpfrl_core.tasks import (
    CartPoleBalance,
    CartPoleTaskConfig,
    DCMotorObservation,
    DCMotorTaskConfig,
    DCMotorTracking,
    KheperaAvoidance,
    KheperaObservation,
    KheperaTaskConfig,
    load_task_file,
    make_task,
)

TASKS = Path(__file__).resolve().parents[1] / "tasks"  # the source tree's task files


def test_eq_6_3_weights_by_the_angle_to_the_region() -> None:
    task = KheperaAvoidance(KheperaTaskConfig(headings_deg=(0.0, 45.0, 90.0, 180.0),
                                              regions_deg=(0.0, 90.0)))  # fmt: skip
    # front: sensors at 0 and 45 degrees, weights 90 and 45; 90 degrees is not within
    np.testing.assert_allclose(task.weights[0], [90 / 135, 45 / 135, 0.0, 0.0])
    # left: 45 (weight 45), 90 (weight 90), 180 (90 away: out), 0 (90 away: out)
    np.testing.assert_allclose(task.weights[1], [0.0, 45 / 135, 90 / 135, 0.0])
    np.testing.assert_allclose(task.inputs([0.3, 0.6, 0.0, 1.0]), [0.4, 0.2])


def test_appendix_d_plain_means_over_the_same_sensors() -> None:
    task = KheperaAvoidance(
        KheperaTaskConfig(
            headings_deg=(0.0, 45.0, 90.0, 180.0), regions_deg=(0.0, 90.0), clustering="mean"
        )
    )
    np.testing.assert_allclose(task.inputs([0.3, 0.6, 0.0, 1.0]), [0.45, 0.3])


def test_max_clustering_lets_one_sensor_make_its_region_near() -> None:
    cfg = KheperaTaskConfig(headings_deg=(0.0, 45.0, 90.0, 180.0), regions_deg=(0.0, 90.0))
    mean = KheperaAvoidance(cfg)
    peak = KheperaAvoidance(dataclasses.replace(cfg, clustering="max"))
    pole = [0.0, 1.0, 0.0, 0.0]  # a thin pole seen by the 45-degree sensor alone, at contact
    # eq. 6.3 dilutes it to a third; the weighted maximum keeps (90 - 45) / 90 of it
    np.testing.assert_allclose(mean.inputs(pole), [1 / 3, 1 / 3])
    np.testing.assert_allclose(peak.inputs(pole), [0.5, 0.5])
    np.testing.assert_allclose(peak.inputs([0.3, 0.6, 0.0, 1.0]), [0.3, 0.3])
    narrow = KheperaAvoidance(dataclasses.replace(cfg, clustering="max", half_width_deg=45.0))
    np.testing.assert_allclose(narrow.inputs(pole), [0.0, 0.0])  # 45 degrees away: outside
    np.testing.assert_allclose(narrow.inputs([0.3, 0.0, 0.6, 0.0]), [0.3, 0.6])
    with pytest.raises(ValueError, match="region 0 has no sensor within 10 degrees"):
        KheperaAvoidance(KheperaTaskConfig(headings_deg=(45.0,), regions_deg=(0.0,),
                                           half_width_deg=10.0))  # fmt: skip


def test_each_region_can_have_its_own_half_width() -> None:
    cfg = KheperaTaskConfig(headings_deg=(0.0, 45.0, 90.0, 180.0), regions_deg=(0.0, 90.0),
                            clustering="max", half_widths_deg=(45.0, 90.0))  # fmt: skip
    task = KheperaAvoidance(cfg)
    pole = [0.0, 1.0, 0.0, 0.0]  # seen by the 45-degree sensor alone, at contact
    # the front (45) no longer sees it; the left region (90) keeps (90 - 45) / 90 of it
    np.testing.assert_allclose(task.inputs(pole), [0.0, 0.5])
    np.testing.assert_allclose(task.inputs([0.6, 0.0, 0.0, 0.0]), [0.6, 0.0])
    same = KheperaAvoidance(dataclasses.replace(cfg, half_widths_deg=(90.0, 90.0)))
    np.testing.assert_allclose(same.weights, KheperaAvoidance(
        dataclasses.replace(cfg, half_widths_deg=())).weights)  # fmt: skip
    for bad, match in (((45.0,), "one per region"), ((0.0, 90.0), r"each must be in \(0, 180\]")):
        with pytest.raises(Exception, match=match):
            dataclasses.replace(cfg, half_widths_deg=bad).check("settings", 2)


def test_smoothing_averages_the_regions_over_the_readings() -> None:
    task = KheperaAvoidance(KheperaTaskConfig(headings_deg=(0.0,), regions_deg=(0.0,),
                                              smoothing=0.75))  # fmt: skip
    first = task.observe(KheperaObservation([0.4]))  # the first reading is taken as it is
    np.testing.assert_allclose(first, [0.4])
    np.testing.assert_allclose(task.observe(KheperaObservation([0.0])), [0.3])
    np.testing.assert_allclose(task.observe(KheperaObservation([0.0])), [0.225])
    task.observe(KheperaObservation([1.0]))  # a refused reading leaves the average alone:
    with pytest.raises(ValueError, match="IR readings in"):
        task.observe(KheperaObservation([float("nan")]))
    np.testing.assert_allclose(task.observe(KheperaObservation([1.0])), [0.5640625])


def test_robot_regions_see_the_right_sensors() -> None:
    task = make_task(load_task_file(TASKS / "khepera_progress.yaml"))  # eq. 6.3 at 0/180/+-90
    front_only = np.zeros(11)
    front_only[[3, 4]] = 1.0  # front_left, front_right
    front, back, left, right = task.inputs(front_only)
    assert front > 0.5 and back == 0.0 and left < 0.1 and right < 0.1
    left_only = np.zeros(11)
    left_only[1] = 1.0  # left_90
    assert np.argmax(task.inputs(left_only)) == 2


def test_the_default_regions_see_one_sensor_at_full_weight_where_it_looks() -> None:
    task = make_task(load_task_file(TASKS / "khepera_avoidance.yaml"))  # max at 0/180/+-45
    for sensor, region in ((2, 2), (5, 3), (8, 1)):  # left_45, right_45, back
        ir = np.zeros(11)
        ir[sensor] = 1.0
        x = task.inputs(ir)
        assert np.argmax(x) == region and x[region] > 0.95, (sensor, x)
    pole = np.zeros(11)
    pole[2] = 1.0  # one sensor at 42.8 degrees touching a pole: the front is near (> 0.15)
    assert task.inputs(pole)[0] > 2 * task.cfg.threshold
    left_90 = np.zeros(11)
    left_90[1] = 1.0  # beside the robot: the front-left region, not the front, reads it
    front, _, front_left, front_right = task.inputs(left_90)
    assert front < task.cfg.threshold < front_left and front_right == 0.0


def test_per_region_rewards_and_the_progress_terms() -> None:
    cfg = KheperaTaskConfig(progress=0.5, turning=0.2, max_wheel_speed=0.1, output_scale=1.0)
    task = KheperaAvoidance(cfg)
    np.testing.assert_array_equal(task.reward(np.array([0.2, 0.0, 0.1, 0.15])), [-1, 0, 0, -1])
    task.wheel_speeds([1.0, 0.5])  # the last command: [0.1, 0.05] m/s, forward with a turn
    r = task.reward(np.zeros(4))
    np.testing.assert_allclose(r, 0.5 * 0.75 - 0.2 * 0.25)
    task.measured_wheels([0.0, 0.0])  # the robot reports it did not move: stalled
    np.testing.assert_allclose(task.reward(np.zeros(4)), 0.0)
    commanded = KheperaAvoidance(
        KheperaTaskConfig(
            progress=0.5, max_wheel_speed=0.1, output_scale=1.0, progress_from="commanded"
        )
    )
    commanded.wheel_speeds([1.0, 1.0])
    commanded.measured_wheels([0.0, 0.0])
    np.testing.assert_allclose(commanded.reward(np.zeros(4)), 0.5)
    shared = KheperaAvoidance(KheperaTaskConfig(reward="shared"))
    np.testing.assert_array_equal(shared.reward(np.array([0.2, 0.0, 0.0, 0.0])), [-1] * 4)


def test_the_ahead_reward_also_charges_the_forward_agent_for_the_regions_ahead() -> None:
    cfg = KheperaTaskConfig(reward="ahead", regions_deg=(0.0, 180.0, 45.0, -45.0))
    task = KheperaAvoidance(cfg)
    # front-left past the threshold: its own agent (turn left) and forward pay
    np.testing.assert_array_equal(task.reward(np.array([0.0, 0.0, 0.2, 0.0])), [-1, 0, -1, 0])
    np.testing.assert_array_equal(task.reward(np.array([0.0, 0.0, 0.0, 0.2])), [-1, 0, 0, -1])
    # the front itself, or two regions ahead: forward pays once
    np.testing.assert_array_equal(task.reward(np.array([0.2, 0.0, 0.2, 0.2])), [-1, 0, -1, -1])
    # behind is not ahead: as per_region
    np.testing.assert_array_equal(task.reward(np.array([0.0, 0.2, 0.0, 0.0])), [0, -1, 0, 0])
    part = KheperaAvoidance(dataclasses.replace(cfg, ahead_weight=0.25))
    np.testing.assert_array_equal(part.reward(np.array([0.0, 0.0, 0.2, 0.0])), [-0.25, 0, -1, 0])
    np.testing.assert_array_equal(part.reward(np.array([0.2, 0.0, 0.2, 0.0])), [-1, 0, -1, 0])
    with pytest.raises(Exception, match="ahead_weight"):
        dataclasses.replace(cfg, ahead_weight=2.0).check("settings", 4)
    per_region = KheperaAvoidance(dataclasses.replace(cfg, reward="per_region"))
    np.testing.assert_array_equal(per_region.reward(np.array([0.0, 0.0, 0.2, 0.0])),
                                  [0, 0, -1, 0])  # fmt: skip


def test_near_cost_charges_each_region_s_agent_as_its_region_closes_in() -> None:
    cfg = KheperaTaskConfig(near_cost=0.4, near_onset=0.05, threshold=0.15)
    task = KheperaAvoidance(cfg)
    np.testing.assert_allclose(task.reward(np.array([0.04, 0.0, 0.05, 0.0])), 0.0)  # far
    # halfway from the onset to the threshold: half the cost, for that region's agent only
    np.testing.assert_allclose(task.reward(np.array([0.10, 0.0, 0.0, 0.125])),
                               [-0.2, 0.0, 0.0, -0.3])  # fmt: skip
    # at the threshold the collision's -1 alone
    np.testing.assert_allclose(task.reward(np.array([0.15, 0.0, 0.12, 0.0])),
                               [-1.0, 0.0, -0.28, 0.0])  # fmt: skip
    off = KheperaAvoidance(KheperaTaskConfig(threshold=0.15))
    np.testing.assert_allclose(off.reward(np.array([0.14, 0.1, 0.1, 0.1])), 0.0)
    with pytest.raises(Exception, match="near_onset"):
        dataclasses.replace(cfg, near_onset=0.15).check("settings", 4)
    KheperaTaskConfig(threshold=0.05).check("settings", 4)  # off: its onset is not checked
    with pytest.raises(Exception, match="near_cost"):
        dataclasses.replace(cfg, near_cost=-1.0).check("settings", 4)


#: Front, a side region at 60 degrees and the back, each seeing its own sensor only; wheels
#: in m/s straight from the learner's output, at most 0.1.
_THREE_REGIONS: dict[str, Any] = {
    "headings_deg": (0.0, 60.0, 180.0), "regions_deg": (0.0, 60.0, 180.0), "clustering": "max",
    "half_width_deg": 30.0, "threshold": 0.15, "max_wheel_speed": 0.1, "output_scale": 1.0}


def test_near_slow_scales_the_forward_part_as_what_is_ahead_closes_in() -> None:
    cfg = KheperaTaskConfig(**_THREE_REGIONS, near_slow=0.8, near_onset=0.05)
    task = KheperaAvoidance(cfg)
    task.observe(KheperaObservation([0.04, 0.0, 0.0]))  # below the onset: the command as it is
    np.testing.assert_allclose(task.wheel_speeds([0.5, 0.7]), [0.05, 0.07])
    task.observe(KheperaObservation([0.10, 0.0, 0.0]))  # halfway: forward 0.06 x 0.6, turn kept
    np.testing.assert_allclose(task.wheel_speeds([0.5, 0.7]), [0.026, 0.046])
    task.observe(KheperaObservation([0.30, 0.0, 0.0]))  # past the threshold: forward x 0.2
    np.testing.assert_allclose(task.wheel_speeds([0.5, 0.7]), [0.002, 0.022])
    np.testing.assert_allclose(task.wheel_speeds([-0.5, -0.5]), [-0.05, -0.05])  # backing away
    task.observe(KheperaObservation([0.0, 0.0, 0.30]))  # what is behind does not slow it
    np.testing.assert_allclose(task.wheel_speeds([0.5, 0.7]), [0.05, 0.07])
    task.observe(KheperaObservation([0.0, 0.30, 0.0]))  # a region ahead to the side does
    np.testing.assert_allclose(task.wheel_speeds([0.5, 0.7]), [0.002, 0.022])
    front = KheperaAvoidance(dataclasses.replace(cfg, near_slow_regions="front"))
    front.observe(KheperaObservation([0.0, 0.30, 0.0]))  # ... unless only the front slows it
    np.testing.assert_allclose(front.wheel_speeds([0.5, 0.7]), [0.05, 0.07])
    front.observe(KheperaObservation([0.10, 0.0, 0.0]))
    np.testing.assert_allclose(front.wheel_speeds([0.5, 0.7]), [0.026, 0.046])
    off = KheperaAvoidance(dataclasses.replace(cfg, near_slow=0.0))
    off.observe(KheperaObservation([0.30, 0.0, 0.0]))
    np.testing.assert_allclose(off.wheel_speeds([0.5, 0.7]), [0.05, 0.07])
    for bad, match in (({"near_slow": 1.5}, "near_slow"), ({"near_onset": 0.15}, "near_onset")):
        with pytest.raises(Exception, match=match):
            dataclasses.replace(cfg, **bad).check("settings", 3)
    from gpfrl_core.config import ConfigError

    with pytest.raises(ConfigError, match=r"settings\.near_slow_regions: 'sides' is not one of"):
        load_task_file({"task": "khepera_avoidance", "learner": "khepera_reflex",
                        "settings": {"near_slow_regions": "sides"}})  # fmt: skip


def test_free_radius_widens_the_turn_only_where_nothing_ahead_is_near() -> None:
    from khepera3.robot import WHEEL_BASE

    cfg = KheperaTaskConfig(**_THREE_REGIONS, free_radius=0.5, free_clear=0.05)
    task = KheperaAvoidance(cfg)
    task.observe(KheperaObservation([0.0, 0.0, 0.0]))  # free: forward 0.05, turn 0.04 -> limit
    limit = 0.5 * WHEEL_BASE / 0.5 * 0.05
    left, right = task.wheel_speeds([0.1, 0.9])
    np.testing.assert_allclose([0.5 * (left + right), 0.5 * (right - left)], [0.05, limit])
    radius = 0.5 * WHEEL_BASE * (left + right) / (right - left)  # the path's curvature
    np.testing.assert_allclose(radius, 0.5)
    left, right = task.wheel_speeds([0.9, 0.1])  # the other way, mirrored
    np.testing.assert_allclose([0.5 * (left + right), 0.5 * (right - left)], [0.05, -limit])
    np.testing.assert_allclose(task.wheel_speeds([0.5, 0.51]), [0.05, 0.051])  # within it
    left, right = task.wheel_speeds([0.5, -0.5])  # a spin on the spot: no forward, no turn
    np.testing.assert_allclose([left, right], [0.0, 0.0], atol=1e-12)
    task.observe(KheperaObservation([0.0, 0.0, 0.30]))  # behind only: still free ahead
    np.testing.assert_allclose(task.wheel_speeds([0.5, -0.5]), [0.0, 0.0], atol=1e-12)
    task.observe(KheperaObservation([0.0, 0.06, 0.0]))  # a region ahead not clear: kept
    np.testing.assert_allclose(task.wheel_speeds([0.1, 0.9]), [0.01, 0.09])
    off = KheperaAvoidance(dataclasses.replace(cfg, free_radius=0.0))
    off.observe(KheperaObservation([0.0, 0.0, 0.0]))
    np.testing.assert_allclose(off.wheel_speeds([0.1, 0.9]), [0.01, 0.09])
    for bad in (-0.1, float("nan")):
        with pytest.raises(Exception, match="free_radius"):
            dataclasses.replace(cfg, free_radius=bad).check("settings", 3)
    for bad in (0.0, 0.2):
        with pytest.raises(Exception, match="free_clear"):
            dataclasses.replace(cfg, free_clear=bad).check("settings", 3)


def test_weave_swings_the_heading_by_its_amplitude_once_per_length_travelled() -> None:
    from khepera3.robot import WHEEL_BASE

    cfg = KheperaTaskConfig(**_THREE_REGIONS, weave_deg=6.0, weave_length=0.2)
    task = KheperaAvoidance(cfg)
    dt, heading, travelled, headings = 0.02, 0.0, 0.0, []
    wheels = None
    for k in range(1000):  # the table asks for straight ahead at half speed: 1 m in 20 s
        task.observe(KheperaObservation([0.0, 0.0, 0.0], wheels, stamp=k * dt))
        wheels = task.wheel_speeds([0.5, 0.5])
        left, right = wheels
        np.testing.assert_allclose(0.5 * (left + right), 0.05)  # the forward part kept
        heading += (right - left) / WHEEL_BASE * dt
        travelled += 0.5 * (left + right) * dt
        headings.append(heading)
    swing = np.degrees(np.asarray(headings))
    assert travelled == pytest.approx(1.0)
    assert swing.max() == pytest.approx(6.0, abs=0.1)
    assert swing.min() == pytest.approx(-6.0, abs=0.1)
    crossings = np.flatnonzero(np.diff(np.sign(swing[5:])) > 0)  # upward, once per swing
    assert len(crossings) in (4, 5)  # 1 m / 0.2 m
    task.observe(KheperaObservation([0.0, 0.0, 0.0], wheels, stamp=1000 * dt))
    np.testing.assert_allclose(task.wheel_speeds([-0.5, -0.5]), [-0.05, -0.05])  # backing
    np.testing.assert_allclose(task.wheel_speeds([0.5, -0.5]), [0.05, -0.05])  # a spin
    off = KheperaAvoidance(dataclasses.replace(cfg, weave_deg=0.0))
    off.observe(KheperaObservation([0.0, 0.0, 0.0], stamp=0.0))
    np.testing.assert_allclose(off.wheel_speeds([0.5, 0.5]), [0.05, 0.05])
    # weave_fade: full where nothing ahead reaches near_onset, none from the threshold on
    fade = KheperaAvoidance(dataclasses.replace(cfg, weave_fade=True, near_onset=0.05))
    fade.observe(KheperaObservation([0.0, 0.0, 0.0], stamp=0.0))  # phase 0: the peak turn
    peak = fade.wheel_speeds([0.5, 0.5])
    assert peak[1] - peak[0] > 0.01
    fade.observe(KheperaObservation([0.0, 0.1, 0.0], stamp=0.0))  # halfway: half the turn
    np.testing.assert_allclose(np.diff(fade.wheel_speeds([0.5, 0.5])), 0.5 * np.diff(peak))
    fade.observe(KheperaObservation([0.2, 0.0, 0.0], stamp=0.0))  # at the threshold: none
    np.testing.assert_allclose(fade.wheel_speeds([0.5, 0.5]), [0.05, 0.05])
    fade.observe(KheperaObservation([0.0, 0.0, 0.9], stamp=0.0))  # behind only: full again
    np.testing.assert_allclose(fade.wheel_speeds([0.5, 0.5]), peak)
    for bad in (-1.0, 50.0, float("nan")):
        with pytest.raises(Exception, match="weave_deg"):
            dataclasses.replace(cfg, weave_deg=bad).check("settings", 3)
    for bad in (0.0, float("inf")):
        with pytest.raises(Exception, match="weave_length"):
            dataclasses.replace(cfg, weave_length=bad).check("settings", 3)


def test_progress_toward_a_near_front_fades_to_nothing_at_progress_clear() -> None:
    cfg = KheperaTaskConfig(progress=0.2, progress_clear=0.15, max_wheel_speed=0.1,
                            output_scale=1.0, progress_from="commanded")  # fmt: skip
    task = KheperaAvoidance(cfg)
    task.wheel_speeds([1.0, 1.0])  # full speed ahead
    np.testing.assert_allclose(task.reward(np.zeros(4)), 0.2)  # the way clear: all of it
    front = np.array([0.075, 0.0, 0.0, 0.0])  # halfway to progress_clear
    np.testing.assert_allclose(task.reward(front), 0.1)
    # at the level nothing is paid; the front's collision (-1 at the threshold) stays
    np.testing.assert_allclose(task.reward(np.array([0.15, 0.0, 0.0, 0.0])), [-1, 0, 0, 0])
    np.testing.assert_allclose(task.reward(np.array([0.0, 0.1, 0.1, 0.1])), 0.2)  # not ahead
    task.wheel_speeds([-1.0, -1.0])  # backing away: the backward cost is kept
    np.testing.assert_allclose(task.reward(front), -0.2)
    with pytest.raises(Exception, match="progress_clear"):
        dataclasses.replace(cfg, progress_clear=-0.1).check("settings", 4)


def test_a_stall_penalises_the_agent_of_the_region_driven_toward() -> None:
    task = KheperaAvoidance(KheperaTaskConfig(stall=1.0, max_wheel_speed=0.1, output_scale=1.0))
    task.wheel_speeds([0.8, 0.8])  # forward at 0.08 m/s
    task.measured_wheels([0.01, 0.01])  # the robot made an eighth of it: blocked
    np.testing.assert_array_equal(task.reward(np.zeros(4)), [-1, 0, 0, 0])  # forward agent
    task.measured_wheels([0.05, 0.05])  # slowed but moving: not a stall
    np.testing.assert_array_equal(task.reward(np.zeros(4)), [0, 0, 0, 0])
    task.wheel_speeds([-0.8, -0.8])
    task.measured_wheels([0.0, 0.0])
    np.testing.assert_array_equal(task.reward(np.zeros(4)), [0, -1, 0, 0])  # backward agent
    task.wheel_speeds([0.2, 0.2])  # slow commands are never a stall
    np.testing.assert_array_equal(task.reward(np.zeros(4)), [0, 0, 0, 0])
    task.wheel_speeds([0.8, -0.8])  # turning in place: no forward command to fall short of
    np.testing.assert_array_equal(task.reward(np.zeros(4)), [0, 0, 0, 0])
    unmeasured = KheperaAvoidance(KheperaTaskConfig(stall=1.0))
    unmeasured.wheel_speeds([12000.0, 12000.0])
    np.testing.assert_array_equal(unmeasured.reward(np.zeros(4)), [0, 0, 0, 0])  # no report
    shared = KheperaAvoidance(
        KheperaTaskConfig(stall=0.5, reward="shared", max_wheel_speed=0.1, output_scale=1.0)
    )
    shared.wheel_speeds([0.8, 0.8])
    shared.measured_wheels([0.0, 0.0])
    np.testing.assert_array_equal(shared.reward(np.zeros(4)), [-0.5] * 4)
    with pytest.raises(Exception, match="stall_ratio"):
        KheperaAvoidance(KheperaTaskConfig(stall=1.0, stall_ratio=1.5)).cfg.check("settings", 4)


def test_circling_costs_the_agent_of_the_side_the_robot_keeps_turning_to() -> None:
    cfg = KheperaTaskConfig(circling=1.0, circling_decay=0.9, max_wheel_speed=0.1,
                            output_scale=1.0, regions_deg=(0.0, 180.0, 45.0, -45.0))  # fmt: skip
    task = KheperaAvoidance(cfg)

    def reward(wheels: list[float]) -> np.ndarray:  # one step, nothing near, these wheels
        return task.reward(task.observe(KheperaObservation(np.zeros(9), np.array(wheels))))

    task.wheel_speeds([0.08, 0.02])  # commanded: a right turn
    # measured: turn (0.02 - 0.08) / 0.2 = -0.3, to the right
    first = reward([0.08, 0.02])
    np.testing.assert_allclose(first, [0.0, 0.0, 0.0, -0.1 * 0.3])  # front_right's agent
    for _ in range(60):  # kept up, the average reaches the turn itself
        last = reward([0.08, 0.02])
    np.testing.assert_allclose(last, [0.0, 0.0, 0.0, -0.3], atol=1e-3)
    # a turn to the left pays first for the right's average
    assert reward([0.02, 0.08])[3] < 0.0
    for _ in range(60):
        last = reward([0.02, 0.08])
    np.testing.assert_allclose(last, [0.0, 0.0, -0.3, 0.0], atol=1e-3)  # front_left's agent
    for _ in range(60):  # straight: the cost fades
        last = reward([0.05, 0.05])
    np.testing.assert_allclose(last, 0.0, atol=1e-3)
    off = KheperaAvoidance(dataclasses.replace(cfg, circling=0.0))
    x = off.observe(KheperaObservation(np.zeros(9), np.array([0.08, 0.02])))
    np.testing.assert_array_equal(off.reward(x), [0, 0, 0, 0])
    for bad in ({"circling": -1.0}, {"circling_decay": 1.0}):
        with pytest.raises(Exception, match=next(iter(bad))):
            dataclasses.replace(cfg, **bad).check("settings", 4)


def test_the_gated_circling_cost_spares_a_step_that_steers_out_of_the_loop() -> None:
    cfg = KheperaTaskConfig(circling=1.0, circling_decay=0.9, circling_gate=True,
                            max_wheel_speed=0.1, output_scale=1.0,
                            regions_deg=(0.0, 180.0, 45.0, -45.0))  # fmt: skip
    task = KheperaAvoidance(cfg)

    def reward(wheels: list[float]) -> np.ndarray:  # one step, nothing near, these wheels
        return task.reward(task.observe(KheperaObservation(np.zeros(9), np.array(wheels))))

    for _ in range(60):  # a right turn kept up: charged to front_right's agent, as ungated
        last = reward([0.08, 0.02])
    np.testing.assert_allclose(last, [0.0, 0.0, 0.0, -0.3], atol=1e-3)
    # straight or to the left while the average still turns right: no charge (ungated, the
    # right's agent would pay about 0.3 for it)
    np.testing.assert_array_equal(reward([0.05, 0.05]), [0.0] * 4)
    np.testing.assert_array_equal(reward([0.02, 0.08]), [0.0] * 4)
    assert reward([0.08, 0.02])[3] < -0.2  # turning right again pays again
    ungated = KheperaAvoidance(dataclasses.replace(cfg, circling_gate=False))
    for _ in range(60):
        ungated.reward(ungated.observe(KheperaObservation(np.zeros(9), np.array([0.08, 0.02]))))
    x = ungated.observe(KheperaObservation(np.zeros(9), np.array([0.05, 0.05])))
    assert ungated.reward(x)[3] < -0.2


def test_the_circling_cost_fades_as_a_side_nears_with_circling_clear() -> None:
    cfg = KheperaTaskConfig(circling=1.0, circling_decay=0.9, circling_clear=0.2,
                            max_wheel_speed=0.1, output_scale=1.0,
                            regions_deg=(0.0, 180.0, 45.0, -45.0))  # fmt: skip
    task = KheperaAvoidance(cfg)
    for _ in range(60):  # a right turn kept up in the open: charged in full
        x = task.observe(KheperaObservation(np.zeros(9), np.array([0.08, 0.02])))
    np.testing.assert_allclose(task.reward(x), [0.0, 0.0, 0.0, -0.3], atol=1e-3)
    # front-left at half the level: half the cost; at the level (a collision there): none
    np.testing.assert_allclose(task.reward(np.array([0.0, 0.0, 0.1, 0.0]))[3], -0.15, atol=1e-3)
    np.testing.assert_allclose(task.reward(np.array([0.0, 0.0, 0.0, 0.1]))[3], -0.15, atol=1e-3)
    np.testing.assert_array_equal(task.reward(np.array([0.0, 0.0, 0.2, 0.0])), [0, 0, -1, 0])
    with pytest.raises(Exception, match="circling_clear"):
        dataclasses.replace(cfg, circling_clear=1.5).check("settings", 4)


def test_the_reach_factor_pays_progress_for_getting_away_not_for_a_small_loop() -> None:
    cfg = KheperaTaskConfig(progress=1.0, reach=0.3, reach_window=10.0, max_wheel_speed=0.1,
                            output_scale=1.0)  # fmt: skip
    straight, loop = KheperaAvoidance(cfg), KheperaAvoidance(cfg)
    ring = np.zeros(9)
    for k in range(400):  # 20 s at 20 Hz: straight at 0.05 m/s; a loop of 0.1 m radius
        t = 0.05 * k
        x_s = straight.observe(KheperaObservation(ring, np.array([0.05, 0.05]), 100.0 + t))
        # a 0.1 m radius at 0.05 m/s: (right - left) / wheel base = 0.05 / 0.1
        x_l = loop.observe(KheperaObservation(ring, np.array([0.0279, 0.0721]), 100.0 + t))
    # straight: 0.5 m in 10 s, beyond reach: progress 0.05 / 0.1 in full
    assert straight.reach_factor == 1.0
    np.testing.assert_allclose(straight.reward(x_s), 0.5)
    # the loop (period 12.6 s): 10 s back it was a chord of 0.12 m away, 0.4 of reach
    assert loop.reach_factor == pytest.approx(0.2 * math.sin(2.5) / 0.3, rel=0.01)
    np.testing.assert_allclose(loop.reward(x_l), 0.5 * loop.reach_factor)
    # the stamps set the time: the same travel read at 10 Hz reaches twice as far per reading
    slow = KheperaAvoidance(cfg)
    for k in range(3):
        slow.observe(KheperaObservation(ring, np.array([0.05, 0.05]), 0.1 * k))
    assert slow.reach_pose.x == pytest.approx(0.01)  # 2 intervals of 0.1 s
    # a stamp going back moves nothing; a gap is integrated over at most half a second
    slow.observe(KheperaObservation(ring, np.array([0.05, 0.05]), 0.0))
    slow.observe(KheperaObservation(ring, np.array([0.05, 0.05]), 60.0))
    assert slow.reach_pose.x == pytest.approx(0.01 + 0.025)
    with pytest.raises(ValueError, match="finite stamp"):
        slow.observe(KheperaObservation(ring, np.array([0.05, 0.05]), float("nan")))
    off = KheperaAvoidance(dataclasses.replace(cfg, reach=0.0))
    for k in range(400):  # the same loop without reach: progress in full
        x_off = off.observe(KheperaObservation(ring, np.array([0.0279, 0.0721]), 0.05 * k))
    assert off.reach_factor == 1.0
    np.testing.assert_allclose(off.reward(x_off), 0.5)
    for bad in ({"reach": -0.1}, {"reach_window": 0.0}, {"reading_period": float("inf")}):
        with pytest.raises(Exception, match=next(iter(bad))):
            dataclasses.replace(cfg, **bad).check("settings", 4)


def test_the_handedness_switch_mirrors_left_and_right_after_a_loop() -> None:
    cfg = KheperaTaskConfig(regions_deg=(0.0, 180.0, 45.0, -45.0), clustering="max",
                            loop_flip=1.0, loop_window=20.0, circling=1.0, max_wheel_speed=0.1,
                            output_scale=1.0)  # fmt: skip
    task = KheperaAvoidance(cfg)
    ring = np.zeros(9)
    ring[2] = 0.5  # left_45 (42.8 degrees) near: the front-left region
    spin = np.array([-0.05, 0.05])  # on the spot to the left: 0.1 / wheel base, 1.13 rad/s
    for k in range(112):  # a full turn takes 2 pi / 1.131 / 0.05 = 111.1 intervals
        x = task.observe(KheperaObservation(ring, spin, 0.05 * k))
        assert not task.mirrored
    assert x[2] > 0.4 and x[3] < 0.05 and task.averaged_turn > 0.0
    assert task.wheel_speeds([1.0, 0.0]).tolist() == [0.1, 0.0]
    x = task.observe(KheperaObservation(ring, spin, 0.05 * 112))  # 112 intervals: a turn
    assert task.mirrored
    # the learner sees the obstacle on its right, turns the other way, and pays there
    assert x[3] > 0.4 and x[2] < 0.05 and task.averaged_turn < 0.0
    # (and its circling cost: the turn is to its right now)
    np.testing.assert_allclose(task.reward(np.where(x > 0.4, 0.2, 0.0))[2:],
                               [0.0, -1.0 - abs(task.averaged_turn)])
    assert task.wheel_speeds([1.0, 0.0]).tolist() == [0.0, 0.1]  # its left wheel is the right
    assert task.last_command.tolist() == [0.0, 0.1]
    # the window starts afresh: another full turn the same way switches back
    for k in range(113, 113 + 111):
        task.observe(KheperaObservation(ring, spin, 0.05 * k))
        assert task.mirrored
    task.observe(KheperaObservation(ring, spin, 0.05 * 224))
    assert not task.mirrored
    # a turn that takes longer than the window for a full turn never switches, nor does the
    # task without loop_flip
    slow, off = KheperaAvoidance(cfg), KheperaAvoidance(dataclasses.replace(cfg, loop_flip=0.0))
    for k in range(2400):  # 2 minutes at 0.3 rad/s: 6 full turns, under one in 20 s
        slow.observe(KheperaObservation(ring, np.array([-0.01326, 0.01326]), 0.05 * k))
        off.observe(KheperaObservation(ring, spin, 0.05 * k))
        assert not slow.mirrored and not off.mirrored
    for bad, message in (({"loop_flip": -1.0}, "loop_flip: must be"),
                         ({"loop_flip": float("nan")}, "loop_flip: must be"),
                         ({"regions_deg": (0.0, 90.0)}, "region 1 .90 degrees. has no mirror"),
                         ({"loop_window": 0.0}, "loop_window: must be")):
        with pytest.raises(Exception, match=message):
            dataclasses.replace(cfg, **bad).check("settings", len(bad.get("regions_deg", "1234")))
    with pytest.raises(Exception, match="loop_flip: not with turn_input"):
        dataclasses.replace(cfg, turn_input=True).check("settings", 5)
    # the switch is the task's: a frozen policy's commands switch hands too
    tf = load_task_file(TASKS / "khepera_avoidance.yaml")
    assert tf.settings.loop_flip > 0.0  # the default ships it
    frozen = Runner(make_task(tf), GPFRL(tf.learner), learning=False)
    first = frozen.step(KheperaObservation(ring, spin, 0.0)).command  # front-left near
    assert first[0] > first[1]  # the held reflex turns the robot right
    weights = frozen.learner.state.w.copy()
    k = 1
    while not frozen.task.mirrored:  # spinning left: two full turns
        assert k < 400
        frozen.step(KheperaObservation(ring, spin, 0.05 * k))
        k += 1
    after = frozen.step(KheperaObservation(ring, spin, 0.05 * k)).command
    np.testing.assert_allclose(after, first[::-1])  # the same table, mirrored: it turns left
    np.testing.assert_array_equal(frozen.learner.state.w, weights)  # and nothing learned


def test_exploration_opens_while_the_robot_stays_put_with_reach_explore() -> None:
    cfg = KheperaTaskConfig(progress=1.0, reach=0.3, reach_progress=False, reach_explore=0.5,
                            max_wheel_speed=0.1, output_scale=1.0)  # fmt: skip
    moving, stuck = KheperaAvoidance(cfg), KheperaAvoidance(cfg)
    ring = np.zeros(9)
    for k in range(300):
        x = moving.observe(KheperaObservation(ring, np.array([0.05, 0.05]), 0.05 * k))
        stuck.observe(KheperaObservation(ring, np.array([0.0, 0.0]), 0.05 * k))
    assert moving.exploration_scale == 0.0 and stuck.exploration_scale == 1.0
    np.testing.assert_allclose(moving.reward(x), 0.5)  # reach_progress off: progress unscaled
    # through the runner, the learner's widths follow the task's scale
    tf = load_task_file(TASKS / "khepera_avoidance.yaml")
    learner = GPFRL(tf.learner.replace(exploration={"width": "constant", "sigma0": 0.3}))
    runner = Runner(stuck, learner)
    runner.step(KheperaObservation(ring, np.array([0.0, 0.0]), 15.0))
    np.testing.assert_allclose(learner.state.sigma, 0.3)
    runner = Runner(moving, learner)
    runner.step(KheperaObservation(ring, np.array([0.05, 0.05]), 15.0))
    np.testing.assert_array_equal(learner.state.sigma, 0.0)
    assert KheperaAvoidance(KheperaTaskConfig()).exploration_scale == 1.0  # off: as configured
    turns = KheperaAvoidance(dataclasses.replace(cfg, reach_explore_agents=(2, 3)))
    for k in range(300):
        turns.observe(KheperaObservation(ring, np.array([0.0, 0.0]), 0.05 * k))
    np.testing.assert_array_equal(turns.exploration_scale, [0.0, 0.0, 1.0, 1.0])
    runner = Runner(turns, learner)
    runner.step(KheperaObservation(ring, np.array([0.0, 0.0]), 15.0))
    np.testing.assert_allclose(learner.state.sigma, [0.0, 0.0, 0.3, 0.3])
    for bad, message in (({"reach_explore": 1.5}, "reach_explore: must be in"),
                         ({"reach": 0.0}, "reach_explore: needs reach"),
                         ({"reach_explore_agents": (4,)}, "reach_explore_agents: agent")):
        with pytest.raises(Exception, match=message):
            dataclasses.replace(cfg, **bad).check("settings", 4)


def test_the_turn_input_is_the_averaged_turn_after_the_regions() -> None:
    cfg = KheperaTaskConfig(circling=1.0, circling_decay=0.5, turn_input=True,
                            max_wheel_speed=0.1, output_scale=1.0)  # fmt: skip
    task = KheperaAvoidance(cfg)
    ring = np.zeros(9)
    ring[1] = 1.0  # the sensor at 76.7 degrees left touching: the left region alone is near
    x = task.observe(KheperaObservation(ring, np.array([0.02, 0.08])))  # a left turn, 0.3
    assert x.shape == (5,) and x[4] == pytest.approx(0.5 * 0.3)
    x = task.observe(KheperaObservation(ring, np.array([0.02, 0.08])))
    assert x[4] == pytest.approx(0.75 * 0.3)
    # the reward reads the regions only, and charges the averaged turn once per observation
    r = task.reward(x)
    assert r.shape == (4,) and r[2] == pytest.approx(-1.0 - 0.75 * 0.3)
    np.testing.assert_array_equal(r[[0, 1, 3]], 0.0)
    assert task.reward(x)[2] == r[2]
    with pytest.raises(Exception, match="got 4 regions and the turn input"):
        cfg.check("settings", 4)
    cfg.check("settings", 5)


def test_wheel_speeds_of_eq_6_7_are_limited() -> None:
    task = KheperaAvoidance(KheperaTaskConfig(max_wheel_speed=0.0833, output_scale=12000.0))
    np.testing.assert_allclose(task.wheel_speeds([6000.0, -6000.0]), [0.04165, -0.04165])
    np.testing.assert_allclose(task.wheel_speeds([36000.0, 0.0]), [0.0833, 0.0])


def test_saturation_scale_keeps_the_curvature_of_a_fast_turning_command() -> None:
    """The mix of docs/gpfrl.md's example rule asks for 2.13 and 0.69 of the maximum."""
    cfg = KheperaTaskConfig(max_wheel_speed=0.1, output_scale=1.0)  # u: in units of the max
    clipped = KheperaAvoidance(cfg).wheel_speeds([2.13, 0.69])
    np.testing.assert_allclose(clipped, [0.1, 0.069])  # appendix D's clip: nearly straight on
    task = KheperaAvoidance(dataclasses.replace(cfg, saturation="scale"))
    np.testing.assert_allclose(task.wheel_speeds([2.13, 0.69]), [0.1, 0.1 * 0.69 / 2.13])
    np.testing.assert_allclose(task.wheel_speeds([-3.0, 1.5]), [-0.1, 0.05])
    np.testing.assert_allclose(task.wheel_speeds([0.4, -0.2]), [0.04, -0.02])  # within: as is


def test_the_robots_limit_scales_both_wheels_and_is_what_the_reward_credits() -> None:
    """A real robot limited to 0.05 m/s (the driver's max_wheel_speed): the learner's turn is
    kept (each wheel clamped alone would make 0.05, 0.05 of 0.0833, 0.0417: no turn at all)."""
    cfg = KheperaTaskConfig(robot_limit=0.05, progress=1.0, progress_from="commanded")
    task = KheperaAvoidance(cfg)
    wheels = task.wheel_speeds([12000.0, 6000.0])  # 0.0833 and 0.04165 m/s asked
    np.testing.assert_allclose(wheels, [0.05, 0.025])
    # the progress term credits what the robot is commanded: (0.05 + 0.025) / 2 / 0.0833
    np.testing.assert_allclose(task.reward(np.zeros(4)), [0.075 / 2 / 0.0833] * 4)
    np.testing.assert_allclose(task.wheel_speeds([1200.0, -600.0]), [0.00833, -0.004165])


def test_cartpole_task_through_the_interface() -> None:
    cp = CartPoleBalance(CartPoleTaskConfig())
    x = cp.observe([2.4, 0.0, 0.0, 0.0])
    assert cp.failed(x) and cp.reward(x) == -1.0
    upright = cp.observe(np.zeros(4))
    assert not cp.failed(upright) and cp.reward(upright) == 0.0
    # the plant's own limits are the task's (gpfrl_core.cartpole_limits)
    assert cp.failed(cp.observe([0.0, 0.0, cartpole_limits.THETA_LIMIT, 0.0]))
    assert not cp.failed(cp.observe([0.0, 0.0, np.nextafter(cartpole_limits.THETA_LIMIT, 0), 0]))
    np.testing.assert_array_equal(cp.command([42.0]), [10.0])
    with pytest.raises(ValueError, match="4 finite"):
        cp.observe([0.0, np.nan, 0.0, 0.0])


def _dc(t: float, angle_deg: float, ref_deg: float, speed: float = 0.0) -> DCMotorObservation:
    return DCMotorObservation(t, math.radians(angle_deg), speed, math.radians(ref_deg))


def test_dc_motor_task_per_controller_sample() -> None:
    dc = DCMotorTracking(DCMotorTaskConfig())
    # the first sample: at rest at 0, reference 90 deg; the limits of a 90 deg step
    np.testing.assert_allclose(dc.observe(_dc(0.0, 0.0, 90.0)), [90.0, 0.0])
    assert dc.iae_max == pytest.approx(1.8 + 8100 / 2000) and dc.itae_max == dc.iae_max / 10
    assert dc.iae == 0.0
    # one control period later, turning at 1 rad/s towards the reference: the error falls
    # at 57.3 deg/s, 5.73 units of 10 deg/s; IAE and ITAE grow by one rectangle
    x = dc.observe(_dc(1e-4, 10.0, 90.0, speed=1.0))
    np.testing.assert_allclose(x, [80.0, -math.degrees(1.0) / 10.0])
    assert dc.iae == pytest.approx(80.0 * 1e-4) and dc.itae == pytest.approx(1e-4 * 80.0 * 1e-4)
    assert not dc.failed(x) and dc.reward(x) == 0.0
    # ten periods without a state (real-time plant): ten periods of error at once
    dc.observe(_dc(11e-4, 10.0, 90.0))
    assert dc.iae == pytest.approx(80.0 * 1e-4 + 80.0 * 1e-3)
    # an inverted reference restarts the indices with the limits of its 180 deg change
    x = dc.observe(_dc(12e-4, 90.0, -90.0))
    assert x[0] == pytest.approx(-180.0) and dc.iae == 0.0
    assert dc.iae_max == pytest.approx(1.8 + 180.0**2 / 2000)
    for k in range(1, 2000):  # at 180 deg of error IAE reaches its 18 deg s after 0.1 s
        x = dc.observe(_dc((12 + k) * 1e-4, 90.0, -90.0))
        if dc.failed(x):
            break
    assert dc.failed(x) and dc.reward(x) == -1.0 and k == 1000
    assert dc.iae == pytest.approx(18.0) and dc.itae < dc.itae_max
    # a new trial starts where the plant is: limits for the error it starts with
    dc.reset()
    x = dc.observe(_dc(1.0, 30.0, -90.0))
    assert not dc.failed(x) and dc.iae == 0.0
    assert dc.iae_max == pytest.approx(1.8 + 120.0**2 / 2000)
    np.testing.assert_array_equal(dc.command([100.0]), [24.0])
    with pytest.raises(ValueError, match="finite"):
        dc.observe(_dc(2.0, math.nan, 0.0))


def test_the_text_s_and_fails_only_when_both_indices_are_over() -> None:
    either = DCMotorTracking(DCMotorTaskConfig())
    both = DCMotorTracking(DCMotorTaskConfig(fail_on_both=True))
    for task in (either, both):
        task.observe(_dc(0.0, 0.0, 90.0))
        task.observe(_dc(0.2, 0.0, 90.0))  # IAE 18 over 5.85, ITAE 3.6 over 0.585
        task.observe(_dc(0.2001, 90.0, 90.0))
    assert either.failed(np.zeros(2)) and both.failed(np.zeros(2))
    relaxed = DCMotorTracking(DCMotorTaskConfig(fail_on_both=True, itae_div=1e-3))
    relaxed.observe(_dc(0.0, 0.0, 90.0))
    relaxed.observe(_dc(0.1, 0.0, 90.0))  # IAE over, ITAE (0.9) under 5850
    assert relaxed.iae >= relaxed.iae_max and not relaxed.failed(np.zeros(2))
    rel_either = DCMotorTracking(DCMotorTaskConfig(itae_div=1e-3))
    rel_either.observe(_dc(0.0, 0.0, 90.0))
    rel_either.observe(_dc(0.1, 0.0, 90.0))
    assert rel_either.failed(np.zeros(2))


def test_khepera_task_through_the_interface() -> None:
    task = KheperaAvoidance(KheperaTaskConfig(progress=0.5, max_wheel_speed=0.1,
                                              output_scale=1.0))  # fmt: skip
    ir = np.zeros(11)
    ir[[3, 4]] = 0.5
    x = task.observe(KheperaObservation(ir))
    np.testing.assert_array_equal(x, task.inputs(ir))
    assert not task.failed(x)
    np.testing.assert_allclose(task.command([1.0, 1.0]), [0.1, 0.1])
    np.testing.assert_allclose(task.reward(np.zeros(4)), 0.5)  # the commanded speeds
    task.observe(KheperaObservation(ir, wheels=[0.0, 0.0]))  # reported with the reading
    np.testing.assert_allclose(task.reward(np.zeros(4)), 0.0)
    with pytest.raises(ValueError, match="finite IR"):
        task.observe(KheperaObservation(np.full(11, np.nan)))
    with pytest.raises(ValueError, match="finite IR"):
        task.observe(KheperaObservation(np.zeros(5)))


def _khepera_runner() -> Runner:
    tf = load_task_file(TASKS / "khepera_avoidance.yaml")  # progress 0.2 x measured speed / max
    return Runner(make_task(tf), GPFRL(tf.learner))


WHEEL_SPEED = 0.0833  # m/s, the shipped task's max_wheel_speed


@pytest.mark.parametrize(
    "bad",
    [
        KheperaObservation(np.zeros(11), wheels=[1.7e308, 1.7e308]),  # m/s: finite, absurd
        KheperaObservation(np.zeros(11), wheels=[1.1, 0.0]),  # over 3 x the top speed (1 m/s)
        KheperaObservation(np.zeros(11), wheels=[math.nan, 0.0]),
        KheperaObservation(np.zeros(11), wheels=[0.0]),
        KheperaObservation(np.full(11, 2.0)),  # normalised readings are in [0, 1]
        KheperaObservation(np.full(11, -0.1)),
        KheperaObservation(np.full(11, math.inf)),
        KheperaObservation(np.zeros(8)),  # the ring has 9 sensors
        KheperaObservation(np.zeros((11, 2))),
    ],
)
def test_an_implausible_khepera_observation_is_refused_and_changes_nothing(
    bad: KheperaObservation,
) -> None:
    """A refused observation raises ValueError before the task or the learner see it: the
    next good one is rewarded and learned as if it never came."""
    runner, twin = _khepera_runner(), _khepera_runner()
    for r in (runner, twin):
        r.step(KheperaObservation(np.zeros(11)))
        r.step(KheperaObservation(np.zeros(11), wheels=[WHEEL_SPEED, WHEEL_SPEED]))
    with pytest.raises(ValueError, match=r"wheel speeds must be 2 finite|finite IR readings in"):
        runner.step(bad)
    after = [r.step(KheperaObservation(np.zeros(11))) for r in (runner, twin)]
    np.testing.assert_array_equal(after[0].reward, 0.2)  # the last good speed: full ahead
    np.testing.assert_array_equal(after[0].reward, after[1].reward)
    np.testing.assert_array_equal(after[0].command, after[1].command)
    np.testing.assert_array_equal(runner.learner.w, twin.learner.w)
    assert runner.learner.steps == twin.learner.steps == 2


def test_a_zeroed_command_is_what_the_task_notes() -> None:
    """When the learner's output is not finite the runner sends 0, and the commanded speeds
    the progress reward falls back on (no speed reported yet) are those zeros, not NaN."""
    runner = _khepera_runner()
    runner.step(KheperaObservation(np.zeros(11)))
    runner.learner.state.w[:] = np.nan
    step = runner.step(KheperaObservation(np.zeros(11)))
    assert step.diverged and np.all(step.command == 0.0)
    runner.learner.state.w[:] = 0.0  # (say) a policy restored: the next reward is finite
    reward = runner.step(KheperaObservation(np.zeros(11))).reward
    # no progress for the zeros; the circling term's average still holds a trace of the first
    # command's slight turn
    np.testing.assert_allclose(reward, 0.0, atol=1e-3)


@pytest.mark.parametrize(
    "state",
    [[0.0, 1.7e308, 0.0, 0.0], [0.0, 0.0, 0.0, -1e3], [1e3, 0.0, 0.0, 0.0], [math.nan] * 4,
     [0.0, 0.0, 0.0]],
)  # fmt: skip
def test_an_implausible_cartpole_state_is_refused(state: list[float]) -> None:
    runner = _cartpole_runner(plant_resets=True)
    runner.step(np.zeros(4))
    with pytest.raises(ValueError, match="4 finite numbers within"):
        runner.step(np.array(state))
    assert runner.learner.steps == 0 and runner.trial == 0
    runner.step(np.zeros(4))
    assert runner.learner.steps == 1


@pytest.mark.parametrize(
    "bad",
    [
        DCMotorObservation(1e-4, 1.7e308, 0.0, math.pi / 2),  # angle (rad)
        DCMotorObservation(1e-4, 0.0, 0.0, 1e4),  # reference (rad)
        DCMotorObservation(1e-4, 0.0, -1e5, math.pi / 2),  # speed (rad/s)
        DCMotorObservation(1.7e308, 0.0, 0.0, math.pi / 2),  # time (s)
        DCMotorObservation(math.nan, 0.0, 0.0, math.pi / 2),
    ],
)
def test_an_implausible_dc_motor_state_is_refused_and_changes_nothing(
    bad: DCMotorObservation,
) -> None:
    """Refused before the indices accumulate: the next state counts its periods from the
    last good one, as if the bad one never came."""
    task, twin = DCMotorTracking(DCMotorTaskConfig()), DCMotorTracking(DCMotorTaskConfig())
    for t in (task, twin):
        t.observe(_dc(0.0, 0.0, 90.0))
    with pytest.raises(ValueError, match="a DC-motor state needs a finite time within"):
        task.observe(bad)
    for t in (task, twin):
        x = t.observe(_dc(2e-4, 10.0, 90.0))
    np.testing.assert_array_equal(task.memory, twin.memory)
    assert not task.failed(x) and task.iae == pytest.approx(80.0 * 2e-4)


def test_a_dc_motor_state_too_far_from_the_last_to_count_its_periods_is_refused() -> None:
    task = DCMotorTracking(DCMotorTaskConfig(period=1e-300))
    task.observe(_dc(0.0, 0.0, 90.0))
    with pytest.raises(ValueError, match="from the last one"):
        task.observe(_dc(1.0, 0.0, 90.0))  # 1e300 periods: no integer the kernel takes


def _cartpole_runner(plant_resets: bool) -> Runner:
    tf = load_task_file(TASKS / "cartpole.yaml")
    return Runner(make_task(tf), GPFRL(tf.learner), plant_resets=plant_resets)


def test_runner_resets_on_the_first_observation_and_learns_on_the_others() -> None:
    runner = _cartpole_runner(plant_resets=True)
    first = runner.step(np.zeros(4))
    assert runner.learner.steps == 0 and first.command is not None and not first.new_trial
    assert abs(first.command[0]) <= 10.0
    runner.step(np.array([0.0, 0.0, 0.01, 0.0]))
    assert runner.learner.steps == 1
    # a failure: a terminal learning step with r = -1; the plant resets itself, so no command
    fail = runner.step(np.array([0.0, 0.0, 0.3, 0.0]))
    assert fail.command is None and fail.new_trial and np.all(fail.reward == -1.0)
    assert runner.learner.steps == 2 and runner.trial == 1
    assert runner.learner.state.counters[1] == 1  # one terminal step
    # the plant's start state begins trial 1: a reset, not a step
    start = runner.step(np.zeros(4))
    assert start.command is not None and runner.learner.steps == 2


def test_runner_starts_the_next_trial_at_once_when_the_plant_does_not_reset() -> None:
    runner = _cartpole_runner(plant_resets=False)
    runner.step(np.zeros(4))
    fail = runner.step(np.array([0.0, 0.0, 0.3, 0.0]))
    assert fail.command is not None and fail.new_trial and runner.trial == 1
    assert runner.learner.steps == 1
    runner.step(np.array([0.0, 0.0, 0.29, 0.0]))  # still past the limit, but a new trial's
    assert runner.learner.steps == 2  # second observation: a step again, and a failure
    assert runner.trial == 2


def test_runner_sends_zero_for_a_diverged_learner_and_a_frozen_one_does_not_learn() -> None:
    runner = _cartpole_runner(plant_resets=True)
    runner.step(np.zeros(4))
    runner.learner.state.w[:] = np.nan
    step = runner.step(np.zeros(4))
    assert step.diverged and np.all(step.command == 0.0)
    frozen = _cartpole_runner(plant_resets=True)
    frozen.learning = False
    frozen.step(np.zeros(4))
    w = frozen.learner.w.copy()
    frozen.step(np.array([0.0, 0.0, 0.3, 0.0]))
    assert frozen.learner.steps == 0 and frozen.trial == 1
    np.testing.assert_array_equal(frozen.learner.w, w)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"task": "hover", "learner": "cartpole"}, r"task: 'hover' is not one of"),
        ({"task": "cartpole", "learner": "cartpole", "extra": 1}, r"extra: unknown key"),
        ({"task": "cartpole", "learner": 3}, r"learner: a configuration name"),
        ({"task": "cartpole", "learner": "cartpole_appendix_b", "settings": {"x_limit": -1.0}},
         r"x_limit, theta_limit_deg and force_max must be > 0"),
        ({"task": "khepera_avoidance", "learner": "khepera_appendix_d",
          "settings": {"regions_deg": [0.0, 90.0]}}, r"settings.regions_deg: the learner has 4"),
        ({"task": "khepera_avoidance", "learner": "khepera_appendix_d",
          "settings": {"progress_agents": [7]}}, r"progress_agents: agent indices are 0..3"),
    ],
)  # fmt: skip
def test_task_file_errors_name_the_key(data: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        load_task_file(data)


def test_declared_prior_adds_to_the_rules_that_use_the_function() -> None:
    from gpfrl_core import GPFRL, load_config
    from gpfrl_core.config import shipped_learner

    cfg = load_config(shipped_learner("khepera_improved"))
    learner = GPFRL(cfg)
    front_near = learner.params.rules[:, 0] == 1
    np.testing.assert_array_equal(learner.w[front_near, 3], 1.0)  # turn_right when front near
    np.testing.assert_array_equal(learner.w[~front_near, 3], 0.0)
    np.testing.assert_array_equal(learner.w[:, :3], 0.0)
    bad = cfg.to_dict()
    bad["actor"]["prior"] = [{"input": "top", "mf": 1, "agent": "forward", "weight": 1.0}]
    assert not learner.params.has_fixed
    with pytest.raises(ValueError, match=r"actor.prior\[0\].input: no input named 'top'"):
        load_config(bad)


@pytest.mark.parametrize("name", ["../tasks/cartpole", "/etc/passwd", ".hidden", "", "nope"])
def test_a_shipped_file_is_found_by_name_only(name: str) -> None:
    """Names from a task file or a parameter are names, never paths out of the package."""
    from gpfrl_core.config import ConfigError, shipped_learner

    with pytest.raises(ConfigError, match="learners: "):
        shipped_learner(name)
    assert shipped_learner("khepera_improved").parent.name == "learners"


def test_a_fixed_prior_is_a_reflex_that_learning_leaves_alone() -> None:
    from gpfrl_core import GPFRL, load_config
    from gpfrl_core.config import shipped_learner

    data = load_config(shipped_learner("khepera_improved")).to_dict()
    data["actor"]["prior"] = [
        {"input": "front", "mf": 1, "agent": "turn_right", "weight": 2.0, "fixed": True},
        {"input": "left", "mf": 1, "agent": "forward", "weight": -1.0},
    ]
    learner = GPFRL(load_config(data))
    rules = learner.params.rules
    held = rules[:, 0] == 1  # front near
    x = [0.3, 0.0, 0.3, 0.0]  # front and left near: both priors' rules fire
    learner.reset(x)
    for _ in range(50):  # every agent punished: all weights fall but the held ones
        learner.step(x, r=-1.0)
    np.testing.assert_array_equal(learner.w[held, 3], 2.0)
    assert np.all(learner.w[~held, 3] < 0.0)
    left_near = rules[:, 2] == 5  # the left input's "near" (functions are numbered in order)
    assert np.all(learner.w[left_near & held, 0] < -1.0)  # not fixed: it learns from -1
