"""A short DC-motor schedule that fails, retries and follows reference changes in 0.3 s, run by
the benchmark's compiled loop: what the tests hold the node's runner and the gymnasium
environment against."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

#: The references (deg) of the three 0.1 s segments.
REFS = np.array([90.0, -90.0, 90.0])
#: The most trials of the schedule.
MAX_TRIALS = 20


class Compiled(NamedTuple):
    compiled: Any  # the learner after the compiled schedule (gpfrl_core.GPFRL)
    learner: Any  # a fresh learner of the same configuration and seed, to run elsewhere
    settings: Any  # the task's settings (gpfrl_core.tasks.DCMotorTaskConfig)
    schedule: Any  # the benchmark's schedule (segment length, ...)
    trials: int  # trials the compiled schedule used
    trials_at: np.ndarray  # per segment, the trial it was passed in (0: not reached)


def compiled_short_schedule(seed: int = 3) -> Compiled:
    """The benchmark's sign-credited prior learner on appendix C's task with a stricter ITAE
    (itae_div 40) and 0.1 s segments, run through ``benchmarks.dc_motor_loop.run_schedule``."""
    from benchmarks import dc_motor as bench
    from benchmarks import dc_motor_loop
    from gpfrl_sim.plants.dc_motor import DCMotorParams

    bench.VARIANTS["_short"] = ("test", "dc_motor_printed",
                                {"actor": {"prior": list(bench.PRIOR_SIGN)}},
                                {"itae_div": 40.0, "segment": 0.1})  # fmt: skip
    try:
        compiled, settings, b = bench.make_learner("_short", seed)
        records = np.zeros((REFS.size, len(dc_motor_loop.SEG_COLUMNS)))
        trials_at = np.zeros(REFS.size, dtype=np.int64)
        used = dc_motor_loop.run_schedule(
            compiled.params, compiled.state, compiled.rng, DCMotorParams(), settings.params(),
            b, 10, np.radians(REFS), MAX_TRIALS, records, trials_at, np.zeros((1, 4)), 0,
        )  # fmt: skip
        learner, settings, b = bench.make_learner("_short", seed)
    finally:
        del bench.VARIANTS["_short"]
    return Compiled(compiled, learner, settings, b, int(used), trials_at)
