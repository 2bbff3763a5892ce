"""The gymnasium environments of the plants: gymnasium's own checker, the registered ids,
seeding, the spaces in SI, termination, truncation and reward, and bad options refused with
the option's name. (How they match the project's graph, benchmarks and learner:
tests/test_gym_envs.py.)"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from typing import Any

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import gpfrl_gym
from gpfrl_core import cartpole_limits
from gpfrl_gym import OptionError
from gpfrl_gym.khepera import UNITS_PER_M_S
from gpfrl_sim.khepera.world import world_from_dict
from khepera3.robot import TOP_WHEEL_SPEED

pytestmark = pytest.mark.usefixtures("ros_workspace")  # shipped worlds and task files

KHEPERA, CARTPOLE, DC_MOTOR = "gpfrl/KheperaIR-v0", "gpfrl/CartPole-v0", "gpfrl/DCMotor-v0"
#: check_env's one remark on a Box action space that is not [-1, 1]: the actions are in SI.
NOT_NORMALISED = "we recommend using a symmetric and normalized space"

CASES = [
    (KHEPERA, {}),
    (KHEPERA, {"world": "cluttered:3", "random_start": True, "wheel_speeds": True}),
    (CARTPOLE, {}),
    (CARTPOLE, {"spread": 0.05}),
    (DC_MOTOR, {}),
    (DC_MOTOR, {"segments": 1, "segment": 0.01, "iae_weight": 1.0}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), CASES)
def test_gymnasium_s_checker_passes(env_id: str, kwargs: dict[str, Any]) -> None:
    env = gymnasium.make(env_id, **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    remarks = [str(w.message) for w in caught if NOT_NORMALISED not in str(w.message)]
    assert not remarks
    env.close()


def test_the_ids_are_registered_on_import_and_by_module_prefix(tmp_path) -> None:
    assert set(gpfrl_gym.ENVIRONMENTS) <= set(gymnasium.registry)
    gpfrl_gym.register()  # again: no warning of an overridden id
    # a fresh interpreter: "gpfrl_gym:<id>" imports the package for the user; and no ROS
    # comes with any of the environments
    probe = ("import gymnasium, sys; env = gymnasium.make('gpfrl_gym:gpfrl/CartPole-v0'); "
             "print(env.unwrapped.__class__.__name__); "
             "[gymnasium.make(i).reset(seed=0) for i in sys.argv[1:]]; "
             "print(sorted(m for m in sys.modules if m.split('.')[0] == 'rclpy'))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", probe, KHEPERA, DC_MOTOR], cwd=tmp_path,
                         capture_output=True, text=True, check=True)  # fmt: skip
    assert out.stdout.splitlines()[-2:] == ["CartPoleEnv", "[]"]


def _rollout(env_id: str, seed: int, steps: int, **kwargs: Any) -> list[Any]:
    env = gymnasium.make(env_id, **kwargs)
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    out = [obs]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out += [obs, reward, terminated, truncated, info]
        if terminated or truncated:
            obs, _ = env.reset()  # the next episode goes on from the seeded generators
            out.append(obs)
    return out


def _same(a: list[Any], b: list[Any]) -> bool:
    return len(a) == len(b) and all(data_equivalence(x, y, exact=True)
                                    for x, y in zip(a, b, strict=True))  # fmt: skip


@pytest.mark.parametrize(("env_id", "kwargs"), [
    (KHEPERA, {"world": "cluttered:3", "random_start": True, "wheel_speeds": True,
               "max_steps": 40}),
    (CARTPOLE, {"spread": 0.05}),
])  # fmt: skip
def test_the_same_seed_gives_the_same_run_and_another_seed_another(env_id, kwargs) -> None:
    first = _rollout(env_id, 5, 100, **kwargs)
    assert _same(first, _rollout(env_id, 5, 100, **kwargs))
    assert not _same(first, _rollout(env_id, 6, 100, **kwargs))


def test_the_khepera_env_in_si() -> None:
    env = gymnasium.make(KHEPERA, wheel_speeds=True).unwrapped
    assert env.action_space.shape == (2,)
    assert env.action_space.high[0] == pytest.approx(TOP_WHEEL_SPEED)  # 0.333 m/s
    obs, info = env.reset(seed=0)
    assert obs.shape == (11,) and obs.dtype == np.float32
    assert np.all((obs[:9] >= 0) & (obs[:9] <= 1))
    assert info["time"] == pytest.approx(0.05)  # the graph's first reading: one period at rest
    # a faster command is scaled down as the driver does (the turn kept) and sent as whole
    # firmware units; the wheels then report that speed (m/s) in the observation
    obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.25]))
    units = info["command"] * UNITS_PER_M_S
    np.testing.assert_allclose(units, np.round(units), atol=1e-9)
    assert info["command"][0] == pytest.approx(TOP_WHEEL_SPEED, abs=1e-5)
    assert info["command"][1] == pytest.approx(TOP_WHEEL_SPEED / 2, abs=1e-5)
    np.testing.assert_allclose(obs[9:], info["command"], atol=1e-6)
    assert reward == pytest.approx(0.75 * TOP_WHEEL_SPEED, abs=1e-5)  # 1 per m/s forward
    assert info["time"] == pytest.approx(0.10) and not terminated and not truncated


def test_the_khepera_env_punishes_each_new_collision_and_truncates() -> None:
    # a pen whose wall is 0.2 m ahead of the start
    wall = world_from_dict({"bounds": [-1.0, -1.0, 0.2, 1.0],
                            "start": {"x": 0.0, "y": 0.0, "yaw": 0.0}})  # fmt: skip
    env = gymnasium.make(KHEPERA, world=wall, max_steps=60, progress=0.0,
                         collision=2.0).unwrapped  # fmt: skip
    env.reset(seed=1)
    rewards, collisions, steps, truncated = [], [], 0, False
    while not truncated:
        _, reward, terminated, truncated, info = env.step(np.array([0.2, 0.2]))
        assert not terminated  # obstacle avoidance never fails
        rewards.append(reward)
        collisions.append(info["new_collisions"])
        steps += 1
    assert steps == 60
    assert sum(collisions) == info["collisions"] == 1  # pushing on: one contact, not 50
    assert rewards == [-2.0 * c for c in collisions]  # progress off: the contact alone
    assert info["in_contact"] and info["distance"] == pytest.approx(0.2 - 0.0674, abs=2e-3)


def test_the_cartpole_env_is_the_task_s() -> None:
    env = gymnasium.make(CARTPOLE).unwrapped
    state, _ = env.reset(seed=0)
    np.testing.assert_array_equal(state, np.zeros(4))  # the dissertation's start
    assert env.action_space.high[0] == cartpole_limits.FORCE_MAX
    rewards, terminated, steps = [], False, 0
    while not terminated:
        state, reward, terminated, truncated, info = env.step(np.array([30.0]))  # pushed on
        rewards.append(reward)
        steps += 1
        assert info["force"] == cartpole_limits.FORCE_MAX and not truncated  # limited
    assert abs(state[2]) >= cartpole_limits.THETA_LIMIT  # the pole fell backwards
    assert state in env.observation_space
    assert rewards == [0.0] * (steps - 1) + [-1.0]
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.array([0.0]))
    env.reset()
    long = gymnasium.make(CARTPOLE, max_steps=5).unwrapped
    long.reset(seed=0)
    assert [long.step(np.array([0.0]))[3] for _ in range(5)] == [False] * 4 + [True]


def test_the_dc_motor_env_tracks_the_project_s_reference() -> None:
    env = gymnasium.make(DC_MOTOR, segments=3, segment=0.01).unwrapped
    obs, info = env.reset(seed=0)
    np.testing.assert_array_equal(obs, [0.0, 0.0, math.pi / 2, math.pi / 2])  # 90 deg ahead
    assert env.action_space.high[0] == 24.0
    refs, truncated, steps = [], False, 0
    while not truncated:  # a crude proportional controller holds the short segments
        obs, reward, terminated, truncated, info = env.step(np.array([200.0 * obs[3]]))
        assert not terminated and reward == 0.0 and abs(info["voltage"]) <= 24.0
        refs.append(obs[2])
        steps += 1
    assert steps == 3 * 100 - 1  # 100 samples of 1e-4 s per segment, the start state the first
    assert refs[:99] == [math.pi / 2] * 99
    assert refs[99:199] == [-math.pi / 2] * 100 and refs[199:] == [math.pi / 2] * 100
    # held at 0 V the lever stays down: eq. 6.23's IAE limit for a 90-degree step, 1.8 + 90^2 /
    # 2000 = 5.85 deg s, ends it after 5.85 / 90 = 0.065 s
    env = gymnasium.make(DC_MOTOR, iae_weight=1.0).unwrapped
    env.reset()
    total, terminated, steps = 0.0, False, 0
    while not terminated:
        obs, reward, terminated, truncated, info = env.step(np.array([0.0]))
        total += reward
        steps += 1
    assert info["iae"] >= info["iae_max"] == pytest.approx(math.radians(5.85))
    assert abs(steps - 650) <= 1
    assert total == pytest.approx(-1.0 - steps * 1e-4 * math.pi / 2, rel=1e-6)
    obs, info = env.reset(options={"segment": 1})  # a retried inversion
    assert obs[2] == -math.pi / 2 and info["segment"] == 1


@pytest.mark.parametrize(("env_id", "kwargs", "option"), [
    (KHEPERA, {"world": "nowhere"}, "world"),
    (KHEPERA, {"world": "mazy:3"}, "world"),
    (KHEPERA, {"world": "cluttered:x"}, "world"),
    (KHEPERA, {"world": 3}, "world"),
    (KHEPERA, {"max_steps": 0}, "max_steps"),
    (KHEPERA, {"max_steps": 10.0}, "max_steps"),
    (KHEPERA, {"random_start": 1}, "random_start"),
    (KHEPERA, {"max_wheel_speed": 1.0}, "max_wheel_speed"),
    (KHEPERA, {"progress": math.nan}, "progress"),
    (KHEPERA, {"render_mode": "human"}, "render_mode"),
    (CARTPOLE, {"force_max": 0.0}, "force_max"),
    (CARTPOLE, {"spread": 0.5}, "spread"),
    (CARTPOLE, {"theta_limit_deg": "12"}, "theta_limit_deg"),
    (DC_MOTOR, {"segment": 0.00015}, "segment"),
    (DC_MOTOR, {"task": "cartpole"}, "task"),
    (DC_MOTOR, {"control_every": 0}, "control_every"),
    (DC_MOTOR, {"task_settings": {"periodd": 1.0}}, "task_settings.periodd"),
    (DC_MOTOR, {"task_settings": {"period": 1.0}}, "task_settings.period"),
    (DC_MOTOR, {"task_settings": {"itae_div": -1.0}}, "task_settings"),
    (DC_MOTOR, {"iae_weight": -1.0}, "iae_weight"),
])  # fmt: skip
@pytest.mark.filterwarnings("ignore:.*render_mode='human' that is not in the possible")
def test_bad_options_are_refused_naming_the_option(env_id, kwargs, option) -> None:
    with pytest.raises(OptionError, match=rf"^{env_id}: option '{option}': "):
        gymnasium.make(env_id, **kwargs)


def test_bad_reset_options_and_actions_are_refused() -> None:
    env = gymnasium.make(KHEPERA).unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2))
    with pytest.raises(OptionError, match=r"reset option 'start': .* overlaps"):
        env.reset(options={"start": (-0.3, 0.25, 0.0)})  # on one of the arena's boxes
    with pytest.raises(OptionError, match="reset option 'start': a pose is 3"):
        env.reset(options={"start": (0.0, 0.0)})
    with pytest.raises(OptionError, match="reset option 'segment': unknown"):
        env.reset(options={"segment": 0})
    _, info = env.reset(options={"start": (0.0, 0.0, 1.0)})
    np.testing.assert_allclose(info["pose"], [0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match="2 finite wheel speeds"):
        env.step(np.array([0.1, math.inf]))
    dc = gymnasium.make(DC_MOTOR, segments=2).unwrapped
    with pytest.raises(OptionError, match=r"reset option 'segment': an integer in 0\.\.1"):
        dc.reset(options={"segment": 2})
