"""The tasks around the learner: eq. 6.3 clustering, rewards, wheel speeds, task files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gpfrl_core.tasks import (
    CartPoleBalance,
    CartPoleTaskConfig,
    DCMotorTaskConfig,
    DCMotorTracking,
    KheperaAvoidance,
    KheperaTaskConfig,
    load_task_file,
    make_task,
)

TASKS = Path(__file__).resolve().parents[1] / "config" / "tasks"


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


def test_robot_regions_see_the_right_sensors() -> None:
    task = make_task(load_task_file(TASKS / "khepera_avoidance.yaml"))
    front_only = np.zeros(11)
    front_only[[3, 4]] = 1.0  # front_left, front_right
    front, back, left, right = task.inputs(front_only)
    assert front > 0.5 and back == 0.0 and left < 0.1 and right < 0.1
    left_only = np.zeros(11)
    left_only[1] = 1.0  # left_90
    assert np.argmax(task.inputs(left_only)) == 2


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


def test_wheel_speeds_of_eq_6_7_are_limited() -> None:
    task = KheperaAvoidance(KheperaTaskConfig(max_wheel_speed=0.0833, output_scale=12000.0))
    np.testing.assert_allclose(task.wheel_speeds([6000.0, -6000.0]), [0.04165, -0.04165])
    np.testing.assert_allclose(task.wheel_speeds([36000.0, 0.0]), [0.0833, 0.0])


def test_cartpole_and_dc_motor_tasks() -> None:
    cp = CartPoleBalance(CartPoleTaskConfig())
    assert cp.failed(np.array([2.4, 0.0, 0.0, 0.0])) and not cp.failed(np.zeros(4))
    assert cp.force([42.0]) == 10.0
    dc = DCMotorTracking(DCMotorTaskConfig())
    dc.restart(90.0, 90.0)
    assert dc.iae_max == pytest.approx(1.8 + 8100 / 2000) and dc.itae_max == dc.iae_max / 10
    np.testing.assert_allclose(dc.inputs(80.0, 0.1), [10.0, 0.0])
    np.testing.assert_allclose(dc.inputs(85.0, 0.1), [5.0, -5.0])
    assert dc.iae == pytest.approx(1.5) and dc.itae == pytest.approx(0.1 + 0.1)
    assert not dc.failed()  # IAE 1.5 < 5.85, ITAE 0.2 < 0.585
    dc.inputs(0.0, 1.0)  # a second at 90 degrees of error
    assert dc.failed()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"task": "hover", "learner": "cartpole"}, r"task: 'hover' is not one of"),
        ({"task": "cartpole", "learner": "cartpole", "extra": 1}, r"extra: unknown key"),
        ({"task": "cartpole", "learner": 3}, r"learner: a configuration name"),
        ({"task": "cartpole", "learner": "cartpole", "settings": {"x_limit": -1.0}},
         r"x_limit, theta_limit_deg and force_max must be > 0"),
        ({"task": "khepera_avoidance", "learner": "khepera_avoidance",
          "settings": {"regions_deg": [0.0, 90.0]}}, r"settings.regions_deg: the learner has 4"),
        ({"task": "khepera_avoidance", "learner": "khepera_avoidance",
          "settings": {"progress_agents": [7]}}, r"progress_agents: agent indices are 0..3"),
    ],
)  # fmt: skip
def test_task_file_errors_name_the_key(data: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        load_task_file(data)


def test_declared_prior_adds_to_the_rules_that_use_the_function() -> None:
    from gpfrl_core import GPFRL, load_config
    from gpfrl_core.config import shipped_config

    cfg = load_config(shipped_config("khepera_improved"))
    learner = GPFRL(cfg)
    front_near = learner.params.rules[:, 0] == 1
    np.testing.assert_array_equal(learner.w[front_near, 3], 1.0)  # turn_right when front near
    np.testing.assert_array_equal(learner.w[~front_near, 3], 0.0)
    np.testing.assert_array_equal(learner.w[:, :3], 0.0)
    bad = cfg.to_dict()
    bad["actor"]["prior"] = [{"input": "top", "mf": 1, "agent": "forward", "weight": 1.0}]
    with pytest.raises(ValueError, match=r"actor.prior\[0\].input: no input named 'top'"):
        load_config(bad)
