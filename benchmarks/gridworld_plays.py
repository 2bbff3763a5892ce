"""What one play of a grid-world method takes and fills, whichever method it is (the GPFRL
loop of :mod:`benchmarks.gridworld_loop` and the baselines of :mod:`benchmarks.tabular`)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray


class Play(NamedTuple):
    """One play's trials: where they start, how long they may run, the generators, the outputs."""

    random_starts: bool  # a random non-goal start every trial, else the grid's start
    max_steps: int  # a trial is cut after this many steps (appendix A has no limit)
    rng: np.random.Generator  # the learner's draws
    rng_env: np.random.Generator  # the grid's draws (starts, slips)
    steps_out: NDArray[np.int64]  # [i]: the steps of trial i; its length is the trials
    starts_out: NDArray[np.int64]  # [i]: the 0-based start state of trial i
