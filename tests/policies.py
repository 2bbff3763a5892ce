"""Policies the tests start nodes with."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def trained_khepera_policy(path: Path, steps: int = 5) -> None:
    """A Khepera policy of the shipped task's learner that has learned ``steps`` steps (what
    a frozen run, the real-robot graph's, may drive), saved to ``path``."""
    from gpfrl_core import GPFRL
    from gpfrl_core.tasks import load_task_file, task_file_path

    learner = GPFRL(load_task_file(task_file_path("khepera_avoidance")).learner)
    learner.reset(np.zeros(learner.n_inputs))
    for _ in range(steps):
        learner.step(np.full(learner.n_inputs, 0.1), 0.0)
    learner.save(path)
