"""The figures of `make demo ARGS='--task cartpole|dc_motor'`: the trials from the learner's
step and trial messages, counted as the benchmark counts them, and the motor's steady-state
error and overshoot of the recorded angle against the recorded reference, on inputs whose
answers are known."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pytest

if TYPE_CHECKING:
    from gpfrl_bringup.khepera_demo import PlantWatch


def _recording(path: Path, samples: list[tuple[float, float, float]]) -> None:
    """dc_motor/reference then dc_motor/state for each (t, angle, reference) in degrees, as
    the plant publishes them and the recorder writes them."""
    import math

    from mcap.writer import Writer
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64

    from gpfrl_bringup.mcap_schemas import message_definition

    with path.open("wb") as stream:
        writer = Writer(stream)
        writer.start(profile="ros2", library="test")
        channels = {}
        for topic, kind in (("/dc_motor/reference", "std_msgs/msg/Float64"),
                            ("/dc_motor/state", "sensor_msgs/msg/JointState")):  # fmt: skip
            schema = writer.register_schema(kind, "ros2msg", message_definition(kind).encode())
            channels[topic] = writer.register_channel(topic, "cdr", schema)
        for i, (t, angle, ref) in enumerate(samples):
            ns = round(t * 1e9)
            data = serialize_message(Float64(data=math.radians(ref)))
            writer.add_message(channels["/dc_motor/reference"], 2 * i, data, ns)
            state = JointState(name=["shaft"], position=[math.radians(angle)])
            state.header.stamp.sec, state.header.stamp.nanosec = divmod(ns, 10**9)
            writer.add_message(channels["/dc_motor/state"], 2 * i + 1, serialize_message(state), ns)
        writer.finish()


def _level(t0: float, target: float, peak: float, settled: float) -> list[tuple[float, ...]]:
    """One 1 s level: the angle at ``peak`` for its first 0.4 s, then at ``settled``."""
    return [(t0 + k / 100, peak if k < 40 else settled, target) for k in range(100)]


@pytest.mark.usefixtures("ros_workspace")
def test_motor_figures_from_a_known_recording(tmp_path: Path) -> None:
    from gpfrl_bringup.khepera_demo import motor_figures

    samples = (
        _level(0.0, 90.0, 40.0, 60.0)  # from hanging: no inversion, not counted
        + _level(1.0, -90.0, -95.0, -89.0)  # 5 deg past, then 1 deg short
        + _level(2.0, 90.0, 92.0, 90.5)  # 2 deg past, then 0.5 deg over
        + _level(3.0, -90.0, 0.0, 0.0)[:20]  # still running: not complete
    )
    folder = tmp_path / "recording"
    folder.mkdir()
    _recording(folder / "rec_0000.mcap", samples)
    both = motor_figures(folder, levels=2)
    assert (both["levels_complete"], both["levels_used"]) == (2, 2)
    assert both["steady_state_error_deg"] == pytest.approx((1.0 + 0.5) / 2)
    assert both["overshoot_deg"] == pytest.approx(5.0)
    last = motor_figures(folder, levels=1)
    assert last["steady_state_error_deg"] == pytest.approx(0.5)
    assert last["overshoot_deg"] == pytest.approx(2.0)
    assert [x["reference_deg"] for x in last["per_level"]] == pytest.approx([-90.0, 90.0])


def test_trials_follow_the_learners_order_not_the_arrival_order() -> None:
    """Steps 1..10 published at times 1..10, trial 1 after step 5 and trial 3 after step 8
    (trial 2's message lost): the trials' steps, whichever order the callbacks ran in."""
    from gpfrl_bringup.khepera_demo import PlantWatch

    w = PlantWatch()
    w.trials[1] = 55  # arrived before the steps that precede it
    w.steps += [(10 * k, k) for k in range(1, 11)]
    w.trials[3] = 85
    assert w.step == 10
    assert w.trial_steps == [5, 0, 3, 2]  # trial 2, lost, starts with trial 1 (0 steps left)
    assert PlantWatch().trial_steps == [0]


def _run(lengths: list[int]) -> PlantWatch:
    """A PlantWatch of a run whose trials lasted ``lengths`` steps, all but the last failed:
    the learner publishes each step, the trial after a failing step, then the step again (the
    plant's reset state is observed without a learning step)."""
    from gpfrl_bringup.khepera_demo import PlantWatch

    w, step = PlantWatch(), 0
    w.steps.append((0, 0))  # the start state: no learning step
    for trial, n in enumerate(lengths, 1):
        for _ in range(n):
            step += 1
            w.steps.append((10 * len(w.steps), step))
        if trial < len(lengths):  # it failed: the next trial's number, then its start state
            w.trials[trial] = 10 * len(w.steps) - 5
            w.steps.append((10 * len(w.steps), step))
    return w


def test_the_trials_are_counted_as_the_benchmark_counts_them() -> None:
    """Section 6.3.1's protocol (gpfrl_core.trials, as benchmarks/cartpole.py counts): a trial
    balances once `balance` steps pass without a failure, so a trial that fails at its
    `balance`-th step has not; the steps the graph runs on after the outcome do not count."""
    from gpfrl_bringup.khepera_demo import plant_summary

    w = _run([3, 5, 7, 2])  # trial 3 lasted 7 steps, then failed; trial 4 while stopping
    s = plant_summary(w, balance=5, max_trials=500)
    assert (s["outcome"], s["learned"], s["trials_to_learn"]) == ("balanced", True, 3)
    assert (s["trials"], s["trial_steps"], s["steps"], s["steps_run"]) == (3, [3, 5, 5], 13, 17)
    s = plant_summary(w, balance=5, max_trials=2)  # two failures end the run first
    assert (s["outcome"], s["learned"], s["trials_to_learn"]) == ("failed", False, None)
    assert (s["trials"], s["trial_steps"], s["steps"]) == (2, [3, 5], 8)
    s = plant_summary(w, balance=8, max_trials=500)  # stopped before either
    assert (s["outcome"], s["trials"], s["trial_steps"]) == ("unfinished", 4, [3, 5, 7, 2])
    assert s["steps"] == s["steps_run"] == 17
    s = plant_summary(_run([3, 5]), balance=5, max_trials=500)  # the last trial still running
    assert (s["outcome"], s["trial_steps"], s["steps"]) == ("balanced", [3, 5], 8)
