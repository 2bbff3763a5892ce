"""The figures of `make demo ARGS='--task cartpole|dc_motor'`: the trials from the learner's
step and trial messages, counted as the benchmark counts them, and the motor's figures (the
benchmark's: trials to learn, steady-state error and overshoot) replayed from the recorded angle
and reference, on inputs whose answers are known."""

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
            state = JointState(name=["shaft"], position=[math.radians(angle)], velocity=[0.0])
            state.header.stamp.sec, state.header.stamp.nanosec = divmod(ns, 10**9)
            writer.add_message(channels["/dc_motor/state"], 2 * i + 1, serialize_message(state), ns)
        writer.finish()


def _level(t0: float, target: float, peak: float, settled: float) -> list[tuple[float, ...]]:
    """One 1 s level of 100 samples: the angle at ``peak`` for its first 0.4 s, then at
    ``settled``."""
    return [(t0 + k / 100, peak if k < 40 else settled, target) for k in range(100)]


@pytest.mark.usefixtures("ros_workspace")
def test_motor_figures_from_a_known_recording(tmp_path: Path) -> None:
    from gpfrl_bringup.khepera_demo import motor_figures
    from gpfrl_core.performance import Schedule

    samples = (
        _level(0.0, 90.0, 40.0, 60.0)  # from hanging: held (no failure), learned in trial 1
        + _level(1.0, -90.0, -95.0, -89.0)  # 5 deg past, then 1 deg short
        + _level(2.0, 90.0, 92.0, 90.5)  # 2 deg past, then 0.5 deg over
        + _level(3.0, -90.0, 0.0, 0.0)[:20]  # after the schedule: not looked at
    )
    folder = tmp_path / "recording"
    folder.mkdir()
    _recording(folder / "rec_0000.mcap", samples)
    task = tmp_path / "lenient.yaml"  # 0.01 s samples, limits no run reaches
    task.write_text("task: dc_motor\nlearner: dc_motor_improved\n"
                    "settings: {period: 0.01, iae_base: 1000000000.0}\n")  # fmt: skip
    figures = motor_figures(folder, str(task), Schedule(1.0, 0.5), inversions=2)
    assert figures["trials_to_learn"] == 1 and figures["trials_used"] == 1
    assert figures["completed"] and figures["inversion_failures"] == 0
    assert figures["steady_state_error_deg"] == pytest.approx((1.0 + 0.5) / 2)
    assert figures["overshoot_deg"] == pytest.approx(5.0)
    assert figures["overshoot_first_step_deg"] == pytest.approx(0.0)
    one = motor_figures(folder, str(task), Schedule(1.0, 0.5), inversions=1)
    assert (one["steady_state_error_deg"], one["overshoot_deg"]) == pytest.approx((1.0, 5.0))


@pytest.mark.usefixtures("ros_workspace")
def test_motor_figures_refuse_a_trial_that_does_not_start_at_rest(tmp_path: Path) -> None:
    """A failure (a strict limit) must be followed by the plant's start state at rest."""
    from gpfrl_bringup.khepera_demo import motor_figures
    from gpfrl_core.performance import Schedule

    folder = tmp_path / "recording"
    folder.mkdir()
    _recording(folder / "rec_0000.mcap", _level(0.0, 90.0, 40.0, 60.0))  # never reset
    task = tmp_path / "strict.yaml"
    task.write_text("task: dc_motor\nlearner: dc_motor_improved\n"
                    "settings: {period: 0.01, iae_base: 0.1}\n")  # fmt: skip
    with pytest.raises(RuntimeError, match="does not start at rest"):
        motor_figures(folder, str(task), Schedule(1.0, 0.5), inversions=1)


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
