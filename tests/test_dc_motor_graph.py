"""The DC-motor graph of ``make demo ARGS='--task dc_motor'`` (dc_motor_sim and gpfrl_node in
lock-step, the recorder) takes the benchmark's learning steps: for the same task file, schedule
and seed, its ``summary.json`` (computed from the recording) holds the figures
``benchmarks/dc_motor.py`` computes in process, trial for trial and to the last bit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

SEED = 0
#: A short schedule (0.1 s levels) and an ITAE limit 4x eq. 6.24's: the first level is held in
#: trial 1, each inversion fails once before it is held (failures, resets and retries).
SEGMENT, SETTLE, INVERSIONS, ITAE_DIV = 0.1, 0.05, 2, 40.0


@pytest.fixture(scope="module")
def demo_run(ros_workspace: Path, ros_isolation: object, tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("dc_motor_demo_short")
    task_file = out / "dc_motor_short.yaml"
    task_file.write_text(f"task: dc_motor\nlearner: dc_motor_improved\n"
                         f"settings: {{itae_div: {ITAE_DIV}}}\n")  # fmt: skip
    proc = subprocess.run(
        [sys.executable, "-m", "gpfrl_bringup.khepera_demo", "--task", "dc_motor",
         "--seed", str(SEED), "--task-file", str(task_file), "--segment", str(SEGMENT),
         "--settle", str(SETTLE), "--inversions", str(INVERSIONS), "--max-steps", "40000",
         "--out", str(out / "run")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    logs = "\n".join(f"--- {p.name} ---\n{p.read_text()}"
                     for p in sorted((out / "run").glob("logs/*.log")))  # fmt: skip
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}\n{logs}"
    return task_file, json.loads((out / "run" / "summary.json").read_text())


def test_the_graph_takes_the_benchmark_s_steps(demo_run: tuple[Path, dict]) -> None:
    from benchmarks import dc_motor as bench
    from gpfrl_core.performance import Schedule
    from gpfrl_core.tasks import load_task_file
    from gpfrl_sim.plants.dc_motor import DCMotorParams

    task_file, summary = demo_run
    test = bench.run_test("prior_strict", SEED, bench.step_refs(INVERSIONS), 100,
                          DCMotorParams(), source=load_task_file(task_file),
                          schedule=Schedule(SEGMENT, SETTLE))  # fmt: skip
    figures = test["figures"]
    # the benchmark's own figures, equal to the bit (a single differing step moves the angle
    # and with it the steady-state error and the overshoot)
    assert {k: summary[k] for k in figures} == figures
    assert figures["completed"] and figures["inversion_failures"] > 0  # failures, then held
    # the learner's own account agrees: one trial per failure, whole levels per trial
    assert summary["trials"] == figures["trials_used"] == 1 + figures["inversion_failures"]
    level = round(SEGMENT / 1e-4)
    assert sum(n // level for n in summary["trial_steps"]) == INVERSIONS + 1
    assert np.isfinite(summary["steady_state_error_deg"])
