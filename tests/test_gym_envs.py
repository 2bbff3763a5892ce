"""The gymnasium environments (package gpfrl_gym) are the project's plants: the Khepera env
reads what the ``make demo`` graph reads for the same seed and commands, starts where the
benchmark's held-out runs start and normalises as the driver does; GPFRL acting through the
cart-pole and DC-motor envs takes the benchmarks' learning steps, weight for weight; and no
node imports gymnasium (it stays out of the nodes' runtime path)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "ros_ws" / "src"

pytestmark = pytest.mark.usefixtures("ros_workspace")


def test_the_khepera_env_reads_what_the_demo_graph_reads() -> None:
    """Fed the commands the graph's learner gave (in one process: gpfrl_bringup.in_process),
    an episode from the world's start with the graph's seed observes the graph's readings
    (ir/proximity) and measured wheel speeds bit for bit, and ends at its pose."""
    import gymnasium

    import gpfrl_gym  # noqa: F401 (registers the ids)
    from gpfrl_bringup.in_process import GraphSettings, KheperaInProcess
    from khepera3.robot import WHEEL_RADIUS

    seed, cycles = 3, 300
    loop = KheperaInProcess("arena", seed=seed)
    seen, commands = [], []
    for _ in range(cycles):
        loop.cycle()
        wheels = (loop.published.wheels * WHEEL_RADIUS).astype(np.float32)  # rad/s -> m/s
        seen.append(np.concatenate([loop.published.proximity[:9], wheels]))
        commands.append(loop.driver.command)  # m/s, limited as the driver limits them
    env = gymnasium.make("gpfrl/KheperaIR-v0", world="arena", wheel_speeds=True,
                         max_wheel_speed=GraphSettings().max_wheel_speed).unwrapped  # fmt: skip
    obs, info = env.reset(seed=seed)
    np.testing.assert_array_equal(obs, seen[0])
    for k in range(1, cycles):
        obs, _, _, _, info = env.step(np.asarray(commands[k - 1]))
        np.testing.assert_array_equal(obs, seen[k], err_msg=f"cycle {k}")
    np.testing.assert_array_equal(info["pose"], loop.sim.pose)
    assert info["collisions"] == loop.sim.collisions
    assert info["time"] == pytest.approx(loop.sim.time)
    assert max(abs(c[0]) + abs(c[1]) for c in commands) > 0.05  # the robot did move


def test_the_khepera_env_runs_the_graph_s_settings() -> None:
    """Control period, integration step, firmware and the IR normalisation are the graph's
    and the driver's (its parameter default and its parameter file)."""
    from gpfrl_bringup.in_process import GraphSettings
    from gpfrl_gym import khepera
    from khepera3.robot import IR_FULL_SCALE
    from khepera_driver.node import DriverSettings

    graph = GraphSettings()
    assert (graph.control_period, graph.sim_step) == (khepera.CONTROL_PERIOD, khepera.SIM_STEP)
    assert graph.firmware_version == khepera.FIRMWARE_VERSION
    config = yaml.safe_load((SRC / "khepera_driver" / "config" / "khepera_driver.yaml").read_text())
    (params,) = (v["ros__parameters"] for v in config.values())
    assert IR_FULL_SCALE == DriverSettings().ir_full_scale == params["ir_full_scale"]
    assert graph.ir_full_scale == IR_FULL_SCALE


def test_random_starts_are_the_benchmark_s_for_the_same_seed() -> None:
    import gymnasium

    import gpfrl_gym  # noqa: F401
    from benchmarks import khepera_learning as bench

    env = gymnasium.make("gpfrl/KheperaIR-v0", world="narrow:7", random_start=True).unwrapped
    world = bench.resolve_world("narrow:7")
    for seed in (1000, 1001):
        _, info = env.reset(seed=seed)
        np.testing.assert_allclose(info["pose"][:2], bench.start_pose(world, seed)[:2])
        expected_yaw = bench.start_pose(world, seed)[2]
        assert math.isclose(math.cos(info["pose"][2] - expected_yaw), 1.0)
    _, first = env.reset()  # no seed: the next start of the same stream
    _, second = env.reset()
    assert not np.array_equal(first["pose"], second["pose"])


def _run_cartpole_env(learner, max_trials: int, max_steps: int):
    """GPFRL through gymnasium.make("gpfrl/CartPole-v0"): the node's task and runner on the
    env's observations, the env reset after each failure (as cartpole_sim resets itself)."""
    import gymnasium

    import gpfrl_gym  # noqa: F401
    from gpfrl_core.runner import Runner
    from gpfrl_core.tasks import load_task_file, make_task, task_file_path

    env = gymnasium.make("gpfrl/CartPole-v0", max_steps=max_steps)
    runner = Runner(make_task(load_task_file(task_file_path("cartpole"))), learner,
                    plant_resets=True)  # fmt: skip
    obs, _ = env.reset(seed=0)
    step = runner.step(obs)
    trials, total = 0, 0
    while True:
        obs, reward, terminated, truncated, _ = env.step(step.command)
        total += 1
        step = runner.step(obs)
        assert reward == step.reward and terminated == (step.command is None)
        if terminated:
            trials += 1
            if trials >= max_trials:
                break
            obs, _ = env.reset()
            step = runner.step(obs)
        elif truncated:
            trials += 1
            break
    return trials, total


def test_gpfrl_through_the_cartpole_env_takes_the_benchmark_s_steps() -> None:
    """The shipped cart-pole learner acting through the env ends, trial for trial, with the
    weights of the benchmark's compiled loop on the plant (benchmarks.cartpole_loop)."""
    from benchmarks.cartpole_loop import run
    from gpfrl_core import GPFRL
    from gpfrl_core.tasks import load_task_file, task_file_path
    from gpfrl_sim.plants.cartpole import CartPoleParams

    tf = load_task_file(task_file_path("cartpole"))  # learners/cartpole_improved.yaml
    compiled, learner = GPFRL(tf.learner.replace(seed=7)), GPFRL(tf.learner.replace(seed=7))
    max_trials, max_steps = 15, 3000
    _, used, total = run(compiled.params, compiled.state, compiled.rng, CartPoleParams(),
                         max_trials, max_steps, True, np.zeros(max_trials + 1, dtype=np.int64),
                         np.zeros(3), np.zeros(4))  # fmt: skip
    trials, steps = _run_cartpole_env(learner, max_trials, max_steps)
    assert (trials, steps) == (used, total) and trials > 1 and steps > 300
    assert learner.steps == compiled.steps == total
    np.testing.assert_array_equal(learner.w, compiled.w)
    np.testing.assert_array_equal(learner.v, compiled.v)


def test_gpfrl_through_the_dc_motor_env_takes_the_benchmark_s_steps() -> None:
    """The benchmark's DC-motor learner acting through the env (a failure: the env reset
    into the segment that failed, as dc_motor_sim retries it) ends with the weights of the
    benchmark's compiled schedule (benchmarks.dc_motor_loop), over failures, retries and
    reference changes (short segments and a stricter ITAE, as tests/test_dc_motor_learning.py)."""
    import gymnasium

    import gpfrl_gym  # noqa: F401
    from gpfrl_core.runner import Runner
    from gpfrl_core.tasks import DCMotorObservation, DCMotorTracking
    from tests.dc_motor_short import MAX_TRIALS, REFS, compiled_short_schedule

    short = compiled_short_schedule()
    compiled, learner, settings, b = short.compiled, short.learner, short.settings, short.schedule
    used, trials_at = short.trials, short.trials_at
    env = gymnasium.make("gpfrl/DCMotor-v0", segments=REFS.size, segment=b.segment,
                         task="dc_motor_printed", task_settings={"itae_div": 40.0})  # fmt: skip
    assert env.unwrapped.settings == settings
    runner = Runner(DCMotorTracking(settings), learner, plant_resets=True)

    def seen(obs: np.ndarray, info: dict) -> DCMotorObservation:
        return DCMotorObservation(info["time"], obs[0], obs[1], obs[2])

    obs, info = env.reset(seed=0)
    step = runner.step(seen(obs, info))
    trials = 1
    while True:
        obs, reward, terminated, truncated, info = env.step(step.command)
        step = runner.step(seen(obs, info))
        assert reward == step.reward and terminated == (step.command is None)
        if terminated:  # the failing segment again, from rest, in a new trial
            if trials >= MAX_TRIALS:
                break
            trials += 1
            obs, info = env.reset(options={"segment": info["segment"]})
            step = runner.step(seen(obs, info))
        elif truncated:  # the last sample of the last segment
            break
    assert used == trials > 1 and trials_at[-1] > 0  # it failed, then passed
    assert learner.steps == compiled.steps > 1000
    np.testing.assert_array_equal(learner.w, compiled.w)
    np.testing.assert_array_equal(learner.v, compiled.v)


# --- gymnasium stays out of the nodes' runtime path ---------------------------------------------

#: Modules that need the ROS 2 launch system (not on PyPI: ros2 launch brings it).
NEEDS_LAUNCH = {"launch", "launch_ros"}

_PROBE = """
import importlib, json, sys
NEEDS_LAUNCH = set(json.loads(sys.argv[1]))
out = {"imported": [], "needs_launch": [], "gymnasium_after": None}
for name in sys.argv[2:]:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as error:
        if error.name.split(".")[0] not in NEEDS_LAUNCH:
            raise
        out["needs_launch"].append(name)
        continue
    out["imported"].append(name)
    if "gymnasium" in sys.modules:
        out["gymnasium_after"] = name
        break
print(json.dumps(out))
"""


def _modules(package: str) -> list[str]:
    """Every module of a workspace package (its source tree), the package first."""
    names = []
    for path in sorted((SRC / package / package).rglob("*.py")):
        parts = path.relative_to(SRC / package).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return sorted(names, key=lambda n: (n.count("."), n))


def _probe(modules: list[str], tmp_path: Path) -> dict:
    launch = json.dumps(sorted(NEEDS_LAUNCH))
    out = subprocess.run([sys.executable, "-c", _PROBE, launch, *modules], cwd=tmp_path,
                         capture_output=True, text=True)  # fmt: skip
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.splitlines()[-1])


def _console_scripts() -> dict[str, str]:
    """Executable name -> module of every package's console_scripts (its setup.py)."""
    import ast

    scripts = {}
    for setup in sorted(SRC.glob("*/setup.py")):
        for node in ast.walk(ast.parse(setup.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and \
                    " = " in node.value and ":" in node.value:  # fmt: skip
                name, target = (s.strip() for s in node.value.split("=", 1))
                scripts[name] = target.split(":")[0]
    return scripts


NODE_PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml")
                       if p.parent.name != "gpfrl_gym" and (p.parent / p.parent.name).is_dir())


@pytest.mark.parametrize("package", NODE_PACKAGES)
def test_no_module_of_the_nodes_packages_imports_gymnasium(package: str, tmp_path: Path) -> None:
    """Each module of every package but gpfrl_gym (the nodes' executables among them),
    imported in a fresh interpreter, leaves gymnasium unimported."""
    modules = _modules(package)
    out = _probe(modules, tmp_path)
    assert out["gymnasium_after"] is None, f"importing {out['gymnasium_after']} imports gymnasium"
    assert sorted(out["imported"] + out["needs_launch"]) == sorted(modules)
    assert set(out["needs_launch"]) <= {"gpfrl_bringup.launch_util"}  # a ROS install's only
    nodes = {m for m in _console_scripts().values() if m.split(".")[0] == package}
    assert nodes <= set(out["imported"])


def test_the_probe_sees_gymnasium_and_every_node_is_covered(tmp_path: Path) -> None:
    """The check above is not blind: importing gpfrl_gym is seen; and every executable of the
    workspace is a module of one of the packages checked."""
    assert _probe(["gpfrl_sim", "gpfrl_gym"], tmp_path)["gymnasium_after"] == "gpfrl_gym"
    scripts = _console_scripts()
    assert {"gpfrl_node", "khepera_driver", "khepera_sim", "cartpole_sim",
            "dc_motor_sim"} <= set(scripts)  # fmt: skip
    assert all(m.split(".")[0] in NODE_PACKAGES for m in scripts.values())


def test_the_random_agent_example_runs(tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "gpfrl_gym.random_agent", "--env",
                          "gpfrl/KheperaIR-v0", "--world", "cluttered:3", "--steps", "40"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert out.returncode == 0, out.stderr
    params, result = (json.loads(line) for line in out.stdout.splitlines()[-2:])
    assert params == {"env": "gpfrl/KheperaIR-v0", "steps": 40, "seed": 0, "world": "cluttered:3"}
    assert result["steps"] == 40 and result["episodes"] == 1 and result["distance_m"] >= 0.0
