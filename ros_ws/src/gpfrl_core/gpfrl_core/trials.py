"""Section 6.3.1's protocol of trials, counted once: a run learns until a trial lasts
``max_steps`` steps (balanced) or ``max_trials`` trials have failed (a failed run).

:func:`outcome` turns what a run did (the length of each trial that failed, in plant steps
with the failing step counted, and the steps of the trial still running) into the protocol's
figures. The cart-pole benchmark (``benchmarks/cartpole.py``) gives it the compiled loop's
record; ``make demo ARGS='--task cartpole'`` gives it the recorded learning steps and trials of
the graph, which runs on for a few steps after the outcome while it stops: those are not
counted, so both report the same figures for the same run.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

BALANCED = "balanced"  # a trial lasted max_steps steps
FAILED = "failed"  # max_trials trials failed first
UNFINISHED = "unfinished"  # neither yet (a run stopped early)


class Outcome(NamedTuple):
    """The protocol's figures of one run."""

    #: BALANCED, FAILED or UNFINISHED.
    outcome: str
    #: Trials counted: those that failed, and the one that balanced or was still running.
    trials: int
    #: Each trial's plant steps (a failed trial's include the failing step); the balancing
    #: trial's are max_steps.
    trial_steps: list[int]
    #: Plant steps (learning steps) from the start to the outcome.
    steps: int

    @property
    def trials_to_learn(self) -> int | None:
        """The number of the trial that balanced (counting from 1), None if none did."""
        return self.trials if self.outcome == BALANCED else None


def outcome(failed: Iterable[int], running: int, max_steps: int, max_trials: int) -> Outcome:
    """The outcome of a run whose trials failed after ``failed`` steps each, in order, and whose
    last trial has lasted ``running`` steps without failing (0: none has begun).

    A trial balances once ``max_steps`` of its steps have passed without a failure: a failed trial
    longer than ``max_steps`` balanced before it failed, the run ends there and what followed is
    not counted; so does the ``max_trials``-th failure.
    """
    if max_steps < 1 or max_trials < 1:
        raise ValueError("max_steps and max_trials must be >= 1")
    lengths: list[int] = []
    total = 0
    for n in failed:
        if n > max_steps:
            break
        lengths.append(int(n))
        total += int(n)
        if len(lengths) >= max_trials:
            return Outcome(FAILED, len(lengths), lengths, total)
    else:
        if running < max_steps:
            lengths.append(int(running))
            return Outcome(UNFINISHED, len(lengths), lengths, total + int(running))
    lengths.append(max_steps)
    return Outcome(BALANCED, len(lengths), lengths, total + max_steps)
