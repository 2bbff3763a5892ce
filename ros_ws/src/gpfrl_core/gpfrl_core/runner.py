"""The task interface and the learning step around it, shared by the learning node and the
in-process loops (no ROS).

A task turns what the plant reports (an *observation*) into the learner's inputs, says whether
the trial failed and what the reward is, and turns the learner's output into a command.
:class:`Runner` is the trial choreography every task shares: the first observation of a trial
resets the learner, every later one is a learning step (r, and a terminal step on a failure),
and after a failure the next trial starts either with the plant's next observation (a plant
that is reset: ``cartpole_sim`` resets itself, ``dc_motor_sim`` on the learner's request; the
failing state gets no command) or at once from the failing state (``plant_resets`` False).
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gpfrl_core.learner import GPFRL


class Task(Protocol):
    """What a task is to the runner (implemented by the classes of ``gpfrl_core.tasks``)."""

    def observe(self, observation: Any) -> NDArray[np.float64]:
        """The learner's inputs for one observation (ValueError: not a usable one)."""
        ...

    def failed(self, x: NDArray[np.float64]) -> bool:
        """Whether the observation that gave ``x`` ends the trial in a failure."""
        ...

    def reward(self, x: NDArray[np.float64]) -> float | NDArray[np.float64]:
        """The reinforcement of the step that led to ``x``: one number or one per agent."""
        ...

    def command(self, u: ArrayLike) -> NDArray[np.float64]:
        """The plant's command (SI units) for the learner's output ``u`` (0 for 0: what is
        sent when the output is not finite)."""
        ...

    def reset(self) -> None:
        """Forget the trial: the next observation starts a new one."""
        ...


class Step(NamedTuple):
    """What one observation did: the command to send (None: none, the plant resets itself),
    the reward, whether the command had to be zeroed (the learner's output not finite) and
    whether a new trial began."""

    command: NDArray[np.float64] | None
    reward: float | NDArray[np.float64]
    diverged: bool
    new_trial: bool


class Runner:
    """One task and one learner: :meth:`step` per observation, as section 5's inner loop.

    ``learning`` False freezes the policy (the learner only exploits it; a trial's first
    observation still resets its state). ``plant_resets``: after a failure the plant starts
    the next trial itself and reports its start state next.
    """

    def __init__(self, task: Task, learner: GPFRL, learning: bool = True,
                 plant_resets: bool = False) -> None:  # fmt: skip
        self.task = task
        self.learner = learner
        self.learning = learning
        self.plant_resets = plant_resets
        #: Trials begun after the first (the count of failures that ended one).
        self.trial = 0
        self._start = True  # the next observation starts a trial

    def step(self, observation: Any) -> Step:
        """Learn from one observation and return the command for it."""
        x = self.task.observe(observation)
        # a task may widen or narrow the learner's exploration for this step
        self.learner.exploration_scale = getattr(self.task, "exploration_scale", 1.0)
        new_trial = False
        if self._start:
            self._start = False
            r: float | NDArray[np.float64] = 0.0
            u = self.learner.reset(x)
        else:
            failed = self.task.failed(x)
            r = self.task.reward(x)
            if failed:  # a terminal step, and no action in the state that failed
                if self.learning:
                    self.learner.observe(x, r, True)
                self.trial += 1
                new_trial = True
                self.task.reset()
                if self.plant_resets:
                    self._start = True
                    return Step(None, r, False, True)
                u = self.learner.reset(self.task.observe(observation))
            elif self.learning:
                u = self.learner.step(x, r)
            else:
                u = self.learner.exploit(x)
        if not np.all(np.isfinite(u)):  # the task notes the command sent, so give it 0
            return Step(self.task.command(np.zeros_like(u)), r, True, new_trial)
        command = self.task.command(u)
        if np.all(np.isfinite(command)):
            return Step(command, r, False, new_trial)
        return Step(np.zeros_like(command), r, True, new_trial)
