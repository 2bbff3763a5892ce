"""What the learning node does around the learner for each task: inputs, rewards, actions.

Each task class implements the interface :class:`gpfrl_core.runner.Task` (inputs from an
observation, failure, reward, command, reset), which :class:`gpfrl_core.runner.Runner` drives
for the node and the benchmarks alike. An observation that no plant can report (not finite, of
the wrong size, or beyond the plausible bounds below) is refused with a ValueError before it
changes anything: it never reaches the learner. A task file (``tasks/<task>.yaml``) names the
learner configuration and the task's own settings. Everything here is plain Python over numpy
(no ROS), so the node, the tests and the benchmarks share it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from gpfrl_core import cartpole_limits, performance
from gpfrl_core.config import (
    ConfigError,
    LearnerConfig,
    build_dataclass,
    choices,
    load_config,
    read_yaml_mapping,
    shipped_file,
    shipped_learner,
)
from khepera3.odometry import Pose2D, WheelOdometry
from khepera3.robot import RING_HEADINGS_DEG, TOP_WHEEL_SPEED, WHEEL_BASE, limit_wheels

TASKS = ("khepera_avoidance", "cartpole", "dc_motor")
#: A command below this fraction of max_wheel_speed is never a stall (a slow robot is not one).
STALL_MIN_SPEED = 0.25
#: Longest time (s) between two readings the reach factor's dead reckoning integrates over (a
#: longer gap, a dropped link, moves the pose by this much of the wheel speeds).
_LONGEST_GAP = 0.5
#: Most poses the reach factor keeps (a 20 s window at 200 readings a second; beyond, the
#: window is shorter).
_TRAIL_MAX = 4096

# --- plausible bounds of what the plants report (SI): a value beyond them is a broken message,
# not a state, and is refused (each is several times anything its plant can reach).
#: |wheel speed| (m/s) a Khepera III reports: three times the fastest a wheel can turn (1 m/s).
PLAUSIBLE_WHEEL_SPEED = 3.0 * TOP_WHEEL_SPEED
#: |x| (m), |x_dot| (m/s), |theta| (rad), |theta_dot| (rad/s) of the cart-pole: the track ends at
#: 2.4 m, the pole fails at 0.21 rad, and a 10 N push does not reach 10 m/s or 10 rad/s first.
PLAUSIBLE_CARTPOLE = 100.0
#: |angle| and |reference| (rad) of the DC motor's output shaft: 160 turns.
PLAUSIBLE_DC_ANGLE = 1000.0
#: |speed| (rad/s) of the output shaft: ten times the bare motor's no-load 924 rad/s.
PLAUSIBLE_DC_SPEED = 1.0e4
#: |time| (s) of a DC-motor state: beyond any ROS stamp (int32 seconds, 2.1e9 s).
PLAUSIBLE_DC_TIME = 1.0e10


def check_wheels(wheels: ArrayLike) -> NDArray[np.float64]:
    """Reported wheel speeds [left, right] (m/s) as an array: two finite speeds within
    +-PLAUSIBLE_WHEEL_SPEED, else ValueError."""
    arr = np.asarray(wheels, dtype=np.float64)
    if arr.shape != (2,) or not np.all(np.abs(arr) <= PLAUSIBLE_WHEEL_SPEED):
        raise ValueError(f"wheel speeds must be 2 finite values within "
                         f"+-{PLAUSIBLE_WHEEL_SPEED:.3g} m/s, got {arr.tolist()}")  # fmt: skip
    return arr


def _within(values: ArrayLike, bound: float) -> bool:
    """Every value finite and within +-bound (NaN fails the comparison)."""
    return bool(np.all(np.abs(np.asarray(values, dtype=np.float64)) <= bound))


# --- Khepera III obstacle avoidance --------------------------------------------------------------
def _scaled(wheels: NDArray[np.float64], limit: float) -> NDArray[np.float64]:
    """[left, right] scaled by one factor to within +-``limit`` (``limit_wheels``)."""
    return np.array(limit_wheels(float(wheels[0]), float(wheels[1]), limit))


def mirror_image(regions_deg: tuple[float, ...], what: str) -> NDArray[np.intp]:
    """For each region (direction, degrees counter-clockwise from forward) the index of its
    mirror image in the robot's forward axis (itself ahead and behind); ConfigError, naming
    ``what``, when a region has none among them (within 1e-6 degrees)."""
    to = np.radians(np.asarray(regions_deg, dtype=np.float64))
    image = np.empty(to.size, dtype=np.intp)
    for k, d in enumerate(to):
        gap = np.abs(np.angle(np.exp(1j * (to + d))))  # angle between region j and -d
        j = int(np.argmin(gap))
        if gap[j] > math.radians(1e-6):
            raise ConfigError(f"{what}: region {k} ({regions_deg[k]:g} degrees) has no mirror "
                              f"image among regions_deg {list(regions_deg)}")  # fmt: skip
        image[k] = j
    return image


@dataclass(frozen=True)
class KheperaTaskConfig:
    """Section 6.2.2: clustering of the IR ring into regions, reward, wheel speeds."""

    #: Headings (degrees, counter-clockwise from forward) of the ring sensors, in the order of
    #: the driver's ``ir/proximity`` array (the first 9 of the robot's 11 readings).
    headings_deg: tuple[float, ...] = RING_HEADINGS_DEG
    #: Directions (degrees) of the regions, in the order of the learner's inputs.
    regions_deg: tuple[float, ...] = (0.0, 180.0, 90.0, -90.0)  # front, back, left, right
    #: angle_weighted: eq. 6.3, weights (90 - angle to the region's direction) over the sensors
    #: within 90 degrees; mean: appendix D's plain means over the same sensors; max: the
    #: largest of those sensors' readings, each times (90 - angle) / 90 (one sensor near an
    #: obstacle makes its region near: a mean dilutes a thin pole seen by one sensor).
    clustering: str = field(default="angle_weighted",
                            metadata=choices("angle_weighted", "mean", "max"))
    #: Half-width (degrees) of a region: the sensors within it count, each weighted by
    #: (half_width - angle to the region's direction) (eq. 6.3: 90).
    half_width_deg: float = 90.0
    #: Half-widths (degrees) per region, in the order of regions_deg, in place of
    #: half_width_deg (empty: half_width_deg for every region). A narrower front region
    #: reads what is ahead, not what the robot passes at its side.
    half_widths_deg: tuple[float, ...] = ()
    #: Exponential smoothing of the region readings over the steps: x = smoothing x_prev +
    #: (1 - smoothing) x_new (0: none, the dissertation's). Damps the IR noise (a fifth of the
    #: reading at 3-10 cm) that can flip the policy from step to step.
    smoothing: float = 0.0
    #: Peak hold of the region readings: x = max(x_new, hold x_prev) (after the smoothing;
    #: 0: none). A thin pole that slips between two sensors' cones as the robot closes in
    #: stays seen, fading by this factor per step.
    hold: float = 0.0
    #: A region reading at or above this is a collision: agent k gets -1 (section 6.2.2.1).
    threshold: float = 0.15
    #: A graded cost before a collision: agent k also gets -near_cost x (x_k - near_onset) /
    #: (threshold - near_onset) while its region k reads between near_onset and the threshold
    #: (at the threshold the collision's -1 takes over), so that closing in on an obstacle is
    #: taught before touching it, also where a sparse world never lets it collide. 0: off.
    near_cost: float = 0.0
    #: Where the graded cost and the slowing before contact start (with near_cost or
    #: near_slow, in [0, threshold)).
    near_onset: float = 0.08
    #: Slowing before contact (declared prior knowledge, the task's: a frozen table slows
    #: too): eq. 6.7's forward part, the mean of the two wheels when it drives forward, is
    #: scaled by 1 - near_slow x ramp before the wheels are held to the maximum, ramp
    #: (x - near_onset) / (threshold - near_onset) in [0, 1] of the nearest of the regions
    #: named by near_slow_regions; the turn, half their difference, is kept, so that the robot
    #: closes in more slowly and turns more sharply on what is ahead. 0: off (the
    #: dissertation's).
    near_slow: float = 0.0
    #: The regions whose reading slows the robot: ahead, those within 90 degrees of forward;
    #: front, the region nearest ahead alone (a wall passed at 45 degrees does not slow it).
    near_slow_regions: str = field(default="ahead", metadata=choices("ahead", "front"))
    #: The widest turn in free space (declared prior knowledge, the task's: a frozen table
    #: keeps it too): while every region ahead reads below free_clear, the turn of eq. 6.7's
    #: wheels (half their difference) is held to at most (WHEEL_BASE / 2) / free_radius times
    #: their forward part (the mean, taken as a magnitude), so that the robot curves on a
    #: radius of free_radius metres or more where nothing calls for a turn. A table that
    #: favours one side where everything is far curves there instead of spinning on the spot.
    #: 0: off (the dissertation's).
    free_radius: float = 0.0
    #: The reading below which a region ahead counts as clear for free_radius (0.03: about
    #: 8 cm from a white obstacle; 0.01: about 12 cm), in (0, threshold).
    free_clear: float = 0.03
    #: The weave (declared prior knowledge, the task's: a frozen table weaves too): while
    #: eq. 6.7's wheels drive forward, a turn is added that swings the heading by up to
    #: weave_deg degrees either way of the path the table asks for, one full swing per
    #: weave_length metres travelled (the turn is proportional to the forward part, so the
    #: path's shape does not depend on the speed). The two front sensors' cones leave a wedge
    #: dead ahead that no ray sees; swinging the heading is meant to sweep it (measured: a
    #: board's end is still seen only the last centimetres before contact, and the weave is
    #: not adopted; benchmarks/khepera_learning.md). The swing is added in the learner's
    #: frame, so at a handedness switch its turn changes sign and the heading's offset can
    #: reach twice weave_deg once. 0: off (the dissertation's).
    weave_deg: float = 0.0
    #: Metres travelled forward per full swing of the weave, > 0.
    weave_length: float = 0.15
    #: The weave fades as what is ahead closes in: its turn times 1 - ramp, ramp 0 -> 1 as the
    #: nearest region ahead reads from near_onset to the threshold (as near_slow's), so that
    #: it sweeps where nothing is seen and leaves the turn to the table near an obstacle.
    weave_fade: bool = False
    #: per_region: agent k is rewarded from region k alone (appendix D); shared: every agent
    #: gets -1 when any region collides; ahead: per_region, and the agent of the region
    #: nearest ahead also gets -ahead_weight when a region ahead of the robot (within 90
    #: degrees of forward) collides: driving on closes on what is ahead to the sides too.
    reward: str = field(default="per_region", metadata=choices("per_region", "shared", "ahead"))
    #: With reward: ahead, what the forward agent pays for a collision ahead to a side (1: as
    #: for its own region's).
    ahead_weight: float = 1.0
    #: Added to every agent's reward per step: progress x (commanded forward speed / max), so
    #: that travelling pays and standing still or spinning does not (0: the dissertation's).
    progress: float = 0.0
    #: The progress term for travelling forward fades as the way ahead closes: times
    #: max(0, 1 - front / progress_clear), front the region nearest ahead. Driving on toward an
    #: obstacle then pays nothing before it is a collision. 0: off (it always pays).
    progress_clear: float = 0.0
    #: The progress term for travelling forward pays in full only while the robot gets away
    #: from where it was: times the reach factor min(1, d / reach), d how far (m, by
    #: reach_measure) the dead-reckoned pose (the reported wheel speeds integrated over the
    #: readings' stamps) got in the last reach_window seconds (reach scaled down while less
    #: time has passed). Loops and shuttles in a pocket then pay little. 0: off.
    reach: float = 0.0
    #: The window (s) of the reach factor.
    reach_window: float = 10.0
    #: How far the robot got in the window: chord, the distance from the pose a window
    #: before; spread, the largest distance of the window's poses from their mean (a shuttle
    #: between a pocket's two ends has a chord of up to its length, a spread of half of it).
    reach_measure: str = field(default="chord", metadata=choices("chord", "spread"))
    #: The reach factor scales the progress term (False: it only drives reach_explore).
    reach_progress: bool = True
    #: The learner's exploration opens as the robot stays put: its widths times
    #: clip(1 - reach factor / reach_explore, 0, 1), so none while it gets away and in full
    #: where it has not left the spot (a loop in a pocket, a shuttle); a frozen policy's too.
    #: Needs reach and a learner with exploration noise. 0: off (widths as configured).
    reach_explore: float = 0.0
    #: The agents (indices) whose exploration reach_explore opens; empty: every agent.
    reach_explore_agents: tuple[int, ...] = ()
    #: Seconds between readings for the dead reckoning when a reading carries no stamp (the
    #: graph's control period).
    reading_period: float = 0.05
    #: The handedness switch: once the robot's heading (the reported wheel speeds integrated
    #: over the readings' stamps) has turned one way by loop_flip full turns within the last
    #: loop_window seconds, the task mirrors left and right for the learner (the regions
    #: swapped with their mirror images, the reported wheel speeds swapped on the way in and the
    #: commanded ones on the way out) until the next such loop. A table that circles a pocket
    #: with the obstacles on one side then follows them on the other, and a gap it passed on
    #: the wrong side lies on its turning side; a frozen table switches too. Needs each region's
    #: mirror image among the regions. 0: off.
    loop_flip: float = 0.0
    #: The window (s) of the handedness switch's turn.
    loop_window: float = 20.0
    #: Subtracted per step: turning x |left - right| / (2 max), against spinning in place.
    turning: float = 0.0
    #: Subtracted per step from the agent of the region on the side the robot keeps turning
    #: toward (the region nearest 90 degrees left or right): circling x |T|, T the exponential
    #: average (factor circling_decay per step) of the signed turn (right - left) / (2 max) of
    #: the wheel speeds (positive to the left). A turn away from an obstacle is brief and
    #: costs little; circling in small loops (the same turn for many seconds) costs its
    #: turning agent. 0: off.
    circling: float = 0.0
    #: The average's factor per step: 0.99 remembers about 100 steps (5 s at 20 Hz).
    circling_decay: float = 0.99
    #: The circling cost only in steps whose own turn (the wheel speeds of the step) goes the
    #: way of the average: a rule that already steers out of the loop (straight, or the other
    #: way) is not charged for the turns before it. False: every step while the average turns.
    circling_gate: bool = False
    #: The circling cost fades as a side region (the regions nearest 90 degrees left and
    #: right) nears an obstacle: times max(0, 1 - the nearer side's reading / circling_clear),
    #: so that a turn away from what is beside the robot is not charged. 0: off.
    circling_clear: float = 0.0
    #: The averaged turn T (above, with circling_decay) is also the learner's last input,
    #: after the regions: a policy that knows it has been turning one way for seconds can
    #: learn to stop, and still does so frozen (the learner needs one more input).
    turn_input: bool = False
    #: The agents (indices) that receive the progress and turning terms; empty: every agent.
    progress_agents: tuple[int, ...] = ()
    #: measured: the progress terms use the wheel speeds the robot reports (the driver's
    #: ``joint_states``: a robot stalled against an obstacle earns nothing), falling back to the
    #: commanded ones until a report arrives; commanded: always the last command.
    progress_from: str = field(default="measured", metadata=choices("measured", "commanded"))
    #: Penalty for a stall: the robot reports less than stall_ratio of the commanded forward
    #: (or backward) speed, so it pushes against something its sensors miss; the agent of the
    #: region it drives toward (forward or backward; every agent with a shared reward) gets
    #: -stall. Needs the measured wheel speeds; 0: off (the dissertation's).
    stall: float = 0.0
    #: Measured / commanded speed below which a step is a stall (commands under
    #: STALL_MIN_SPEED x max_wheel_speed are never one).
    stall_ratio: float = 0.25
    #: Largest wheel speed (m/s); the learner's output is scaled so that eq. 6.7's
    #: (Vmax / 2) * v reaches it (appendix D: 12000 firmware units, about 0.083 m/s).
    max_wheel_speed: float = 0.0833
    #: Scale of the learner's output to eq. 6.7: wheel = u * max_wheel_speed / output_scale
    #: (appendix D's gain of 12000 with A_forward = 2.5: u = 12000 * v).
    output_scale: float = 12000.0
    #: How eq. 6.7's wheel speeds are held to max_wheel_speed: clip, each wheel on its own
    #: (appendix D: a fast forward command with a turn in it loses most of the turn, 2.13 and
    #: 0.69 of the maximum become 1 and 0.69); scale, both wheels by one factor
    #: (khepera3.robot.limit_wheels), so that the path's curvature is kept (1 and 0.32).
    saturation: str = field(default="clip", metadata=choices("clip", "scale"))
    #: The robot's own wheel limit (m/s, the driver's max_wheel_speed): a faster command is
    #: scaled down as the driver scales it (both wheels by one factor,
    #: ``khepera3.robot.limit_wheels``), so that the progress terms credit the command the robot
    #: gets; 0: none (gpfrl_node's parameter ``max_wheel_speed`` sets it).
    robot_limit: float = 0.0

    def check(self, path: str, n_inputs: int) -> None:
        if len(self.regions_deg) + int(self.turn_input) != n_inputs:
            turn = " and the turn input" if self.turn_input else ""
            raise ConfigError(
                f"{path}.regions_deg: the learner has {n_inputs} inputs, "
                f"got {len(self.regions_deg)} regions{turn}"
            )
        if not self.headings_deg:
            raise ConfigError(f"{path}.headings_deg: needs the ring sensors' headings")
        if not 0.0 < self.threshold <= 1.0:
            raise ConfigError(f"{path}.threshold: must be in (0, 1], got {self.threshold}")
        for name in ("progress_agents", "reach_explore_agents"):
            if any(not 0 <= k < len(self.regions_deg) for k in getattr(self, name)):
                raise ConfigError(f"{path}.{name}: agent indices are "
                                  f"0..{len(self.regions_deg) - 1}")  # fmt: skip
        if self.max_wheel_speed <= 0.0 or self.output_scale <= 0.0:
            raise ConfigError(f"{path}: max_wheel_speed and output_scale must be > 0")
        if not self.robot_limit >= 0.0:
            raise ConfigError(f"{path}.robot_limit: must be >= 0, got {self.robot_limit}")
        if not 0.0 < self.half_width_deg <= 180.0:
            raise ConfigError(f"{path}.half_width_deg: must be in (0, 180], "
                              f"got {self.half_width_deg}")  # fmt: skip
        if self.half_widths_deg and len(self.half_widths_deg) != len(self.regions_deg):
            raise ConfigError(f"{path}.half_widths_deg: one per region "
                              f"({len(self.regions_deg)}), got {len(self.half_widths_deg)}")
        if any(not 0.0 < h <= 180.0 for h in self.half_widths_deg):
            raise ConfigError(f"{path}.half_widths_deg: each must be in (0, 180], "
                              f"got {list(self.half_widths_deg)}")  # fmt: skip
        if not (math.isfinite(self.near_cost) and self.near_cost >= 0.0):
            raise ConfigError(f"{path}.near_cost: must be finite and >= 0, got {self.near_cost}")
        if not 0.0 <= self.near_slow <= 1.0:
            raise ConfigError(f"{path}.near_slow: must be in [0, 1], got {self.near_slow}")
        if not (math.isfinite(self.free_radius) and self.free_radius >= 0.0):
            raise ConfigError(f"{path}.free_radius: must be finite and >= 0 (m), "
                              f"got {self.free_radius}")  # fmt: skip
        if not (math.isfinite(self.weave_deg) and 0.0 <= self.weave_deg <= 45.0):
            raise ConfigError(f"{path}.weave_deg: must be in [0, 45] (degrees), "
                              f"got {self.weave_deg}")  # fmt: skip
        if not (math.isfinite(self.weave_length) and self.weave_length > 0.0):
            raise ConfigError(f"{path}.weave_length: must be finite and > 0 (m), "
                              f"got {self.weave_length}")  # fmt: skip
        if self.free_radius > 0.0 and not 0.0 < self.free_clear < self.threshold:
            raise ConfigError(f"{path}.free_clear: must be in (0, threshold {self.threshold:g}), "
                              f"got {self.free_clear}")  # fmt: skip
        if (self.near_cost > 0.0 or self.near_slow > 0.0 or self.weave_fade) and not (
                0.0 <= self.near_onset < self.threshold):
            raise ConfigError(f"{path}.near_onset: must be in [0, threshold {self.threshold:g}), "
                              f"got {self.near_onset}")  # fmt: skip
        if not 0.0 <= self.ahead_weight <= 1.0:
            raise ConfigError(f"{path}.ahead_weight: must be in [0, 1], got {self.ahead_weight}")
        if not self.circling >= 0.0:
            raise ConfigError(f"{path}.circling: must be >= 0, got {self.circling}")
        if not 0.0 <= self.circling_clear <= 1.0:
            raise ConfigError(f"{path}.circling_clear: must be in [0, 1], "
                              f"got {self.circling_clear}")  # fmt: skip
        if not 0.0 <= self.progress_clear <= 1.0:
            raise ConfigError(f"{path}.progress_clear: must be in [0, 1], "
                              f"got {self.progress_clear}")  # fmt: skip
        if not 0.0 <= self.reach_explore <= 1.0:
            raise ConfigError(f"{path}.reach_explore: must be in [0, 1], "
                              f"got {self.reach_explore}")  # fmt: skip
        if self.reach_explore > 0.0 and self.reach == 0.0:
            raise ConfigError(f"{path}.reach_explore: needs reach (> 0)")
        if not (math.isfinite(self.loop_flip) and self.loop_flip >= 0.0):
            raise ConfigError(f"{path}.loop_flip: must be finite and >= 0, got {self.loop_flip}")
        if self.loop_flip > 0.0 and self.turn_input:
            raise ConfigError(f"{path}.loop_flip: not with turn_input (the averaged turn would "
                              "change sign at each switch)")  # fmt: skip
        if self.loop_flip > 0.0:
            mirror_image(self.regions_deg, f"{path}.loop_flip")
        for name in ("reach", "reach_window", "reading_period", "loop_window"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0) or (name != "reach" and value == 0.0):
                bound = ">= 0" if name == "reach" else "> 0"
                raise ConfigError(f"{path}.{name}: must be finite and {bound}, got {value}")
        for name in ("smoothing", "hold", "circling_decay"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ConfigError(f"{path}.{name}: must be in [0, 1), got {getattr(self, name)}")
        if self.stall < 0.0 or not 0.0 < self.stall_ratio < 1.0:
            raise ConfigError(
                f"{path}: stall must be >= 0 and stall_ratio in (0, 1), "
                f"got {self.stall} and {self.stall_ratio}"
            )


class KheperaAvoidance:
    """Regions from IR readings (eq. 6.3), per-agent rewards, wheel speeds (eq. 6.5-6.7)."""

    def __init__(self, cfg: KheperaTaskConfig) -> None:
        self.cfg = cfg
        headings = np.radians(np.asarray(cfg.headings_deg))
        weights = np.zeros((len(cfg.regions_deg), len(headings)))
        widths = np.asarray(cfg.half_widths_deg or [cfg.half_width_deg] * len(cfg.regions_deg),
                            dtype=np.float64)  # fmt: skip
        for k, direction in enumerate(np.radians(np.asarray(cfg.regions_deg))):
            angle = np.degrees(np.abs(np.angle(np.exp(1j * (headings - direction)))))
            inside = angle < widths[k]
            weights[k] = np.where(inside, widths[k] - angle, 0.0)
            if cfg.clustering == "mean":
                weights[k] = inside.astype(float)
        empty = np.flatnonzero(weights.sum(axis=1) == 0.0)
        if empty.size:
            raise ConfigError(f"khepera: region {int(empty[0])} has no sensor within "
                              f"{widths[empty[0]]:g} degrees")  # fmt: skip
        self._max = cfg.clustering == "max"
        self._scale = cfg.saturation == "scale"
        self.weights = weights / (widths[:, None] if self._max
                                  else weights.sum(axis=1, keepdims=True))  # fmt: skip
        to = np.radians(np.asarray(cfg.regions_deg))  # the regions nearest ahead and behind
        self._front = int(np.argmax(np.cos(to)))
        self._ahead = np.cos(to) > 1e-9  # the regions within 90 degrees of forward
        self._back = int(np.argmin(np.cos(to)))
        self._left = int(np.argmax(np.sin(to)))  # the regions nearest 90 degrees to each side
        self._right = int(np.argmin(np.sin(to)))
        self._turn = 0.0  # the circling term's average turn
        self._last_wheels = np.zeros(2)
        # near_slow: whether every region ahead slows the robot (or the front alone), and the
        # last reading's factor
        self._slow_ahead = cfg.near_slow_regions == "ahead"
        self._slow_factor = 1.0
        # free_radius: the turn's limit per unit of forward part, and whether it applies now
        self._free_turn = 0.5 * WHEEL_BASE / cfg.free_radius if cfg.free_radius > 0.0 else 0.0
        self._free = False
        # weave: the turn per unit of forward part at the swing's peak, and the swing's phase
        self._weave = (math.radians(cfg.weave_deg) * 2.0 * math.pi / cfg.weave_length
                       * 0.5 * WHEEL_BASE)  # fmt: skip
        self._weave_phase = 0.0
        self._weave_factor = 1.0  # 1 - the nearest region ahead's ramp with weave_fade
        self._measured: NDArray[np.float64] | None = None
        self._smoothed: NDArray[np.float64] | None = None
        self._held: NDArray[np.float64] | None = None
        # the reach factor's dead reckoning: the pose, the last stamp, (time, x, y) per reading
        self._odometry = WheelOdometry(travel_variance=0.0)
        self._stamp: float | None = None
        self._elapsed = 0.0
        self._trail: deque[tuple[float, float, float]] = deque(maxlen=_TRAIL_MAX)
        self._reach_factor = 1.0
        self._started = False  # a reading was taken (the first moves nothing)
        # the handedness switch: each region's mirror image, the heading changes (time, rad) of
        # the window and their sum, and how often it has changed hands (odd: mirrored now)
        self._image = mirror_image(cfg.regions_deg, "khepera") if cfg.loop_flip > 0.0 else None
        self._turns: deque[tuple[float, float]] = deque()
        self._turned = 0.0
        self._switches = 0

    def measured_wheels(self, wheels: ArrayLike) -> None:
        """The wheel speeds [left, right] (m/s) the robot reports, for the progress terms
        (ValueError, and nothing noted, for what :func:`check_wheels` refuses)."""
        self._measured = check_wheels(wheels)

    @property
    def n_sensors(self) -> int:
        return self.weights.shape[1]

    @property
    def last_command(self) -> NDArray[np.float64]:
        """The last wheel speeds [left, right] (m/s) :meth:`wheel_speeds` gave (a copy)."""
        return self._last_wheels.copy()

    @property
    def averaged_turn(self) -> float:
        """T, the circling term's averaged signed turn (positive to the left; see
        ``circling``), as :meth:`observe` last updated it."""
        return self._turn

    @property
    def mirrored(self) -> bool:
        """Whether the handedness switch (``loop_flip``) has the learner's left and right
        swapped now (after an odd number of :attr:`switches`)."""
        return self._switches % 2 == 1

    @property
    def switches(self) -> int:
        """How many times the handedness switch has changed hands so far."""
        return self._switches

    @property
    def reach_pose(self) -> Pose2D:
        """The reach factor's dead-reckoned pose (from where the first reading was taken)."""
        return self._odometry.pose

    @property
    def reach_factor(self) -> float:
        """The reach factor of the progress term (see ``reach``) as :meth:`observe` last set it
        (1 without ``reach``)."""
        return self._reach_factor

    @property
    def exploration_scale(self) -> float | NDArray[np.float64]:
        """The factor on the learner's exploration widths for this reading, one or one per
        agent (``reach_explore``; 1 without it)."""
        level = self.cfg.reach_explore
        if level <= 0.0:
            return 1.0
        scale = min(1.0, max(0.0, 1.0 - self._reach_factor / level))
        if not self.cfg.reach_explore_agents:
            return scale
        per_agent = np.zeros(len(self.cfg.regions_deg))
        per_agent[list(self.cfg.reach_explore_agents)] = scale
        return per_agent

    def inputs(self, proximity: ArrayLike) -> NDArray[np.float64]:
        """Eq. 6.3 (or the weighted maximum of ``clustering: max``): region readings from the
        normalised ring readings (the first n_sensors)."""
        ir = np.asarray(proximity, dtype=np.float64)
        if ir.shape[0] < self.n_sensors:
            raise ValueError(f"expected at least {self.n_sensors} IR readings, got {ir.shape[0]}")
        ring = np.clip(ir[: self.n_sensors], 0.0, 1.0)
        if self._max:
            return np.max(self.weights * ring, axis=1)
        return self.weights @ ring

    def reward(self, regions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Section 6.2.2.1's -1 per colliding region (or shared), plus the progress terms for
        the last wheel speeds (measured or commanded), the circling term and the stall penalty.
        ``regions``: what :meth:`observe` returned (the turn input, if any, last: not a region)."""
        regions = regions[: len(self.cfg.regions_deg)]
        hit = regions >= self.cfg.threshold
        r = -hit.astype(np.float64) if self.cfg.reward != "shared" else -float(hit.any())
        r = np.broadcast_to(r, regions.shape).astype(np.float64)
        if self.cfg.reward == "ahead" and np.any(hit[self._ahead]):
            r[self._front] = min(r[self._front], -self.cfg.ahead_weight)
        if self.cfg.near_cost > 0.0:
            r -= self.cfg.near_cost * np.where(hit, 0.0, self._near_ramp(regions))
        vmax = self.cfg.max_wheel_speed
        left, right = self._term_wheels()
        bonus = self.cfg.progress * (left + right) / (2.0 * vmax)
        if bonus > 0.0 and self.cfg.progress_clear > 0.0:
            bonus *= max(0.0, 1.0 - regions[self._front] / self.cfg.progress_clear)
        if bonus > 0.0 and self.cfg.reach_progress:
            bonus *= self._reach_factor
        bonus -= self.cfg.turning * abs(left - right) / (2.0 * vmax)
        if self.cfg.progress_agents:
            r[list(self.cfg.progress_agents)] += bonus
        else:
            r += bonus
        if self.cfg.circling > 0.0:  # observe() keeps the average
            side = self._left if self._turn > 0.0 else self._right
            cost = self.cfg.circling * abs(self._turn)
            if self.cfg.circling_clear > 0.0:
                nearer = max(regions[self._left], regions[self._right])
                cost *= max(0.0, 1.0 - nearer / self.cfg.circling_clear)
            if not self.cfg.circling_gate or (right - left) * self._turn > 0.0:
                r[side] -= cost
        if self.cfg.stall > 0.0 and self._measured is not None:
            commanded = (self._last_wheels[0] + self._last_wheels[1]) / 2.0
            made = (self._measured[0] + self._measured[1]) / 2.0
            if abs(commanded) >= STALL_MIN_SPEED * vmax and made / commanded < self.cfg.stall_ratio:
                if self.cfg.reward != "shared":  # the agent of the region driven toward
                    r[self._front if commanded > 0.0 else self._back] -= self.cfg.stall
                else:
                    r -= self.cfg.stall
        return r

    def _robot_wheels(self) -> NDArray[np.float64]:
        """[left, right] (m/s) of the robot: the reported speeds, or the last command
        (``progress_from: commanded``, or before any report)."""
        use_measured = self.cfg.progress_from == "measured" and self._measured is not None
        return self._measured if use_measured else self._last_wheels  # type: ignore[return-value]

    def _term_wheels(self) -> NDArray[np.float64]:
        """[left, right] (m/s) for the progress and circling terms: :meth:`_robot_wheels` as
        the learner sees them (swapped while the handedness switch mirrors)."""
        wheels = self._robot_wheels()
        return wheels[::-1] if self.mirrored else wheels

    def wheel_speeds(self, u: ArrayLike) -> NDArray[np.float64]:
        """Eq. 6.7: [left, right] in m/s from the learner's output, its forward part slowed near
        what is ahead (``near_slow``), limited to the maximum (each wheel clipped, or both
        scaled with ``saturation: scale``) and to the robot's limit (the turn kept)."""
        vmax = self.cfg.max_wheel_speed
        wheels = np.asarray(u, dtype=np.float64) * vmax / self.cfg.output_scale
        if self.cfg.near_slow > 0.0 or self._free or self._weave > 0.0:
            wheels = self._shaped(wheels)
        wheels = _scaled(wheels, vmax) if self._scale else np.clip(wheels, -vmax, vmax)
        if self.mirrored:  # the learner's left is the robot's right
            wheels = wheels[::-1].copy()
        if self.cfg.robot_limit > 0.0:
            wheels = _scaled(wheels, self.cfg.robot_limit)
        self._last_wheels = wheels
        return wheels

    def _near_ramp(self, x: NDArray[np.float64] | float) -> NDArray[np.float64]:
        """0 -> 1 as a region reads from near_onset to the threshold: the graded cost's
        (``near_cost``) and the slowing's (``near_slow``)."""
        onset = self.cfg.near_onset  # minimum and maximum: cheaper than np.clip on one value
        return np.minimum(np.maximum((x - onset) / (self.cfg.threshold - onset), 0.0), 1.0)

    def _shaped(self, wheels: NDArray[np.float64]) -> NDArray[np.float64]:
        """``wheels`` as forward part (their mean) and turn (half their difference):
        ``near_slow`` scales a forward part that drives forward by the last reading's factor;
        ``weave_deg`` adds its swing's turn, in proportion to a forward part that drives forward;
        in free space ``free_radius`` holds the turn to its limit times the forward part."""
        forward, turn = 0.5 * (wheels[0] + wheels[1]), 0.5 * (wheels[1] - wheels[0])
        shaped = False
        if self.cfg.near_slow > 0.0 and forward > 0.0:
            forward *= self._slow_factor
            shaped = True
        if self._weave > 0.0 and forward > 0.0:  # d(heading)/ds = A (2 pi / length) cos(phase)
            turn += self._weave * self._weave_factor * math.cos(self._weave_phase) * forward
            shaped = True
        if self._free and abs(turn) > self._free_turn * abs(forward):
            turn = math.copysign(self._free_turn * abs(forward), turn)
            shaped = True
        return np.array([forward - turn, forward + turn]) if shaped else wheels

    # --- the task interface (gpfrl_core.runner.Task) ---------------------------------------
    def observe(self, observation: KheperaObservation) -> NDArray[np.float64]:
        """The regions (eq. 6.3) of a reading (and, with ``turn_input``, the averaged turn
        last), after noting the wheel speeds reported with it.
        ValueError, and nothing noted, unless the reading has at least n_sensors values, each
        in [0, 1] (normalised), the speeds pass :func:`check_wheels` and the stamp, if any, is
        finite."""
        ir = np.asarray(observation.proximity, dtype=np.float64)
        if ir.ndim != 1 or ir.size < self.n_sensors or not np.all((ir >= 0.0) & (ir <= 1.0)):
            raise ValueError(f"expected at least {self.n_sensors} finite IR readings in [0, 1], "
                             f"got {np.round(ir, 3).tolist()}")  # fmt: skip
        if observation.stamp is not None and not math.isfinite(observation.stamp):
            raise ValueError(f"expected a finite stamp, got {observation.stamp}")
        wheels = None if observation.wheels is None else check_wheels(observation.wheels)
        if wheels is not None:
            self._measured = wheels
        x = self.inputs(ir)
        a = self.cfg.smoothing
        if a > 0.0:
            x = x if self._smoothed is None else a * self._smoothed + (1.0 - a) * x
            self._smoothed = x
        if self.cfg.hold > 0.0:
            x = x if self._held is None else np.maximum(x, self.cfg.hold * self._held)
            self._held = x
        fade = self._weave > 0.0 and self.cfg.weave_fade
        if self.cfg.near_slow > 0.0 or fade or self._free_turn > 0.0:
            ahead = float(x[self._ahead].max())  # the nearest region ahead, taken once
            if self.cfg.near_slow > 0.0:  # the nearest of near_slow_regions sets the factor
                nearest = ahead if self._slow_ahead else float(x[self._front])
                self._slow_factor = 1.0 - self.cfg.near_slow * float(self._near_ramp(nearest))
            if fade:
                self._weave_factor = 1.0 - float(self._near_ramp(ahead))
            if self._free_turn > 0.0:  # free space: nothing ahead reads from free_clear
                self._free = ahead < self.cfg.free_clear
        if self.cfg.circling > 0.0 or self.cfg.turn_input:
            # T, the exponential average of the signed turn (right - left) / (2 max)
            left, right = self._term_wheels()
            d, vmax = self.cfg.circling_decay, self.cfg.max_wheel_speed
            self._turn = d * self._turn + (1.0 - d) * (right - left) / (2.0 * vmax)
        if self.cfg.reach > 0.0 or self.cfg.loop_flip > 0.0 or self._weave > 0.0:
            dt = self._advance(observation.stamp)
            if self._weave > 0.0:  # the swing advances with the forward travel of the wheels
                left, right = self._robot_wheels()
                travel = max(0.0, 0.5 * (left + right)) * dt
                self._weave_phase = (self._weave_phase + 2.0 * math.pi * travel
                                     / self.cfg.weave_length) % (2.0 * math.pi)  # fmt: skip
            if self.cfg.reach > 0.0:
                self._update_reach(dt)
            if self.cfg.loop_flip > 0.0:
                self._update_loop(dt)
        if self.mirrored:
            x = x[self._image]
        if self.cfg.turn_input:
            x = np.append(x, self._turn)
        return x

    def _advance(self, stamp: float | None) -> float:
        """The seconds since the last reading (0 at the first; ``reading_period`` without
        stamps; clamped to [0, _LONGEST_GAP]: a stamp going back moves nothing), added to the
        time elapsed."""
        dt = self.cfg.reading_period
        if stamp is not None and self._stamp is not None:
            dt = min(max(stamp - self._stamp, 0.0), _LONGEST_GAP)
        self._stamp = stamp if stamp is not None else self._stamp
        if not self._started:
            self._started = True
            return 0.0
        self._elapsed += dt
        return dt

    def _update_loop(self, dt: float) -> None:
        """The handedness switch (``loop_flip``): add the heading change of the robot's wheel
        speeds over ``dt`` to the window's; a turn of loop_flip full turns one way in it
        swaps left and right for the learner and starts the window afresh (the averaged turn
        T changes sign with the learner's frame)."""
        left, right = self._robot_wheels()
        d_yaw = (right - left) / WHEEL_BASE * dt
        turns = self._turns
        if len(turns) == _TRAIL_MAX:  # readings faster than the window can hold
            self._turned -= turns.popleft()[1]
        turns.append((self._elapsed, d_yaw))
        self._turned += d_yaw
        while turns and turns[0][0] <= self._elapsed - self.cfg.loop_window:
            self._turned -= turns.popleft()[1]
        if abs(self._turned) >= 2.0 * math.pi * self.cfg.loop_flip:
            self._switches += 1
            turns.clear()
            self._turned = 0.0
            self._turn = -self._turn

    def _update_reach(self, dt: float) -> None:
        """Dead-reckon the pose over the ``dt`` s since the last reading (the robot's wheel
        speeds, held over it) and set the reach factor from the pose reach_window seconds
        before."""
        if self._trail:
            left, right = self._robot_wheels()
            self._odometry.move(left * dt, right * dt)
        pose = self._odometry.pose
        trail, window = self._trail, self.cfg.reach_window
        trail.append((self._elapsed, pose.x, pose.y))
        while len(trail) > 1 and trail[1][0] <= self._elapsed - window:
            trail.popleft()  # keep the newest pose at least a window old
        t0, x0, y0 = trail[0]
        span = self._elapsed - t0
        if span <= 0.0:
            self._reach_factor = 1.0
            return
        if self.cfg.reach_measure == "spread":
            xy = np.asarray(trail)[:, 1:]
            got = float(np.sqrt(np.max(np.sum((xy - xy.mean(axis=0)) ** 2, axis=1))))
        else:
            got = math.hypot(pose.x - x0, pose.y - y0)
        reach = self.cfg.reach * min(1.0, span / window)
        self._reach_factor = min(1.0, got / reach)

    def failed(self, regions: NDArray[np.float64]) -> bool:
        """Never: obstacle avoidance has no trials."""
        return False

    def command(self, u: ArrayLike) -> NDArray[np.float64]:
        """Eq. 6.7's wheel speeds [left, right] (m/s)."""
        return self.wheel_speeds(u)

    def reset(self) -> None:
        """Nothing: the task never fails."""


class KheperaObservation(NamedTuple):
    """One reading: the normalised ring readings in the driver's order, the wheel speeds
    [left, right] (m/s) the robot last reported (None before any report) and its stamp."""

    proximity: ArrayLike
    wheels: ArrayLike | None = None
    #: When the reading was taken (s, any origin; None: ``reading_period`` after the last).
    stamp: float | None = None


# --- cart-pole ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class CartPoleTaskConfig:
    """Section 6.3.1: failure and the force (defaults: ``gpfrl_core.cartpole_limits``)."""

    x_limit: float = cartpole_limits.X_LIMIT  # m
    theta_limit_deg: float = cartpole_limits.THETA_LIMIT_DEG
    force_max: float = cartpole_limits.FORCE_MAX  # N

    def check(self, path: str, n_inputs: int) -> None:
        if n_inputs != 4:
            raise ConfigError(f"{path}: the cart-pole learner needs 4 inputs, has {n_inputs}")
        if self.x_limit <= 0.0 or self.theta_limit_deg <= 0.0 or self.force_max <= 0.0:
            raise ConfigError(f"{path}: x_limit, theta_limit_deg and force_max must be > 0")


class CartPoleBalance:
    """Inputs [x, x_dot, theta, theta_dot] (SI), failure (r = -1), force (N)."""

    def __init__(self, cfg: CartPoleTaskConfig) -> None:
        self.cfg = cfg
        self._theta_limit = cartpole_limits.to_radians(cfg.theta_limit_deg)

    def observe(self, observation: ArrayLike) -> NDArray[np.float64]:
        """The plant's state [x (m), x_dot (m/s), theta (rad), theta_dot (rad/s)] as inputs
        (ValueError unless each is within +-PLAUSIBLE_CARTPOLE)."""
        state = np.asarray(observation, dtype=np.float64)
        if state.shape != (4,) or not _within(state, PLAUSIBLE_CARTPOLE):
            raise ValueError(f"a cart-pole state is 4 finite numbers within "
                             f"+-{PLAUSIBLE_CARTPOLE:g}, got {state.tolist()}")  # fmt: skip
        return state

    def failed(self, state: NDArray[np.float64]) -> bool:
        """|x| >= x_limit or |theta| >= theta_limit."""
        return bool(cartpole_limits.failed(float(state[0]), float(state[2]),
                                           self.cfg.x_limit, self._theta_limit))  # fmt: skip

    def reward(self, state: NDArray[np.float64]) -> float:
        """-1 on a failure, else 0 (section 6.3.1)."""
        return -1.0 if self.failed(state) else 0.0

    def command(self, u: ArrayLike) -> NDArray[np.float64]:
        """[force] in N, limited to +-force_max."""
        return np.array([self.force(u)])

    def force(self, u: ArrayLike) -> float:
        return float(np.clip(np.asarray(u, dtype=np.float64)[0], -self.cfg.force_max,
                             self.cfg.force_max))  # fmt: skip

    def reset(self) -> None:
        """Nothing to forget between trials."""


# --- DC motor ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class DCMotorTaskConfig:
    """Section 6.3.2: inputs error (deg) and error rate (units of rate_unit deg/s), IAE/ITAE
    failure, voltage; per controller sample as ``gpfrl_core.performance`` computes them."""

    #: The controller's sample period (s): dc_motor_sim's control_every x tau. The inputs and
    #: the indices advance by whole periods between two states (one in lock-step).
    period: float = 1e-4
    #: deg/s per unit of the error-rate input (-speed / rate_unit): 10 puts Table 6.12's
    #: +-35/+-70 at 350/700 deg/s.
    rate_unit: float = 10.0
    #: |error rate| limit in input units (appendix C's 0.1 deg per 1e-5 s plant step).
    rate_limit: float = 1000.0
    #: Failure when IAE >= iae_base + delta^2 / iae_jump_div or ITAE >= IAE_max / itae_div
    #: (eq. 6.23-6.25: 1.8, 2000, 10), the indices accumulated since the reference last
    #: changed (delta: that change, degrees) or the trial began (delta: its first error).
    iae_base: float = 1.8
    iae_jump_div: float = 2000.0
    itae_div: float = 10.0
    #: Eq. 6.25 as printed (ITAE *and* IAE over their limits) instead of appendix C's *or*.
    fail_on_both: bool = False
    voltage_max: float = 24.0

    def check(self, path: str, n_inputs: int) -> None:
        if n_inputs != 2:
            raise ConfigError(f"{path}: the DC-motor learner needs 2 inputs, has {n_inputs}")
        if self.period <= 0.0 or self.rate_unit <= 0.0 or self.rate_limit <= 0.0:
            raise ConfigError(f"{path}: period, rate_unit and rate_limit must be > 0")
        if self.iae_jump_div <= 0.0 or self.itae_div <= 0.0:
            raise ConfigError(f"{path}: iae_jump_div and itae_div must be > 0")
        if self.voltage_max <= 0.0:
            raise ConfigError(f"{path}.voltage_max: must be > 0")

    def params(self) -> performance.TrackingParams:
        """The settings in the form the kernels take."""
        return performance.TrackingParams(
            self.period, self.rate_unit, self.rate_limit, self.iae_base, self.iae_jump_div,
            self.itae_div, self.fail_on_both, self.voltage_max,
        )  # fmt: skip


class DCMotorObservation(NamedTuple):
    """One state of the plant: its time (s), the output shaft's angle (rad) and speed (rad/s),
    and the reference (rad) at that time."""

    time: float
    angle: float
    velocity: float
    reference: float


def _memory_slot(slot: int, doc: str) -> Any:
    """A read-only view of one slot of a tracking memory (``gpfrl_core.performance``)."""
    return property(lambda self: float(self.memory[slot]), doc=doc)


class DCMotorTracking:
    """Error inputs, the IAE/ITAE performance index of eq. 6.19-6.25, the voltage (the kernels
    of ``gpfrl_core.performance``, which the benchmark's compiled loop runs too)."""

    def __init__(self, cfg: DCMotorTaskConfig) -> None:
        self.cfg = cfg
        self.params = cfg.params()
        self.memory = performance.new_memory()
        self._time: float | None = None
        self._failed = False

    def observe(self, observation: DCMotorObservation) -> NDArray[np.float64]:
        """[error (deg), error rate (units of rate_unit deg/s)] of one state; accumulates the
        indices over the whole control periods since the last state (by its time)."""
        time, angle, velocity, reference = (float(v) for v in observation)
        if not (abs(time) <= PLAUSIBLE_DC_TIME and abs(velocity) <= PLAUSIBLE_DC_SPEED
                and _within((angle, reference), PLAUSIBLE_DC_ANGLE)):  # fmt: skip
            raise ValueError(
                f"a DC-motor state needs a finite time within +-{PLAUSIBLE_DC_TIME:g} s, an angle "
                f"and a reference within +-{PLAUSIBLE_DC_ANGLE:g} rad and a speed within "
                f"+-{PLAUSIBLE_DC_SPEED:g} rad/s, got {[time, angle, velocity, reference]}"
            )
        gap = 0.0 if self._time is None else (time - self._time) / self.cfg.period
        if not abs(gap) < 2.0**62:  # periods between two states, as an int64 the kernel takes
            raise ValueError(f"a DC-motor state {time - self._time:g} s from the last one")
        periods = max(0, round(gap))
        self._time = time
        x = np.zeros(2)
        self._failed = bool(performance.track(self.memory, reference, angle, velocity,
                                              periods, self.params, x))  # fmt: skip
        return x

    def failed(self, x: NDArray[np.float64]) -> bool:
        """Eq. 6.25 as appendix C tests it, at the last observation."""
        return self._failed

    def reward(self, x: NDArray[np.float64]) -> float:
        """-1 on a failure, else 0."""
        return -1.0 if self._failed else 0.0

    def command(self, u: ArrayLike) -> NDArray[np.float64]:
        """[voltage] in V, limited to +-voltage_max."""
        return np.array([self.voltage(u)])

    def voltage(self, u: ArrayLike) -> float:
        return float(performance.voltage(float(np.asarray(u, dtype=np.float64)[0]), self.params))

    def reset(self) -> None:
        """The next observation starts a trial (rate 0, the indices restarted for its error)."""
        performance.begin_trial(self.memory)
        self._failed = False

    reference = _memory_slot(performance.REF, "reference (deg) of the current segment")
    iae = _memory_slot(performance.IAE, "IAE (deg s) since the indices restarted")
    itae = _memory_slot(performance.ITAE, "ITAE (deg s^2) since the indices restarted")
    iae_max = _memory_slot(performance.IAE_MAX, "eq. 6.23's limit of the current segment")
    itae_max = _memory_slot(performance.ITAE_MAX, "eq. 6.24's limit of the current segment")


# --- task files ----------------------------------------------------------------------------------
_TASK_CONFIGS = {
    "khepera_avoidance": KheperaTaskConfig,
    "cartpole": CartPoleTaskConfig,
    "dc_motor": DCMotorTaskConfig,
}
_TASK_CLASSES: dict[str, Any] = {
    "khepera_avoidance": KheperaAvoidance,
    "cartpole": CartPoleBalance,
    "dc_motor": DCMotorTracking,
}


@dataclass(frozen=True)
class TaskFile:
    """A task file: the task, the learner's configuration and the task's settings."""

    task: str
    learner: LearnerConfig
    settings: Any


def shipped_task_file(name: str) -> Path:
    """A task file shipped with the package: ``tasks/<name>.yaml``."""
    return shipped_file("tasks", name)


def task_file_path(task: str) -> Path:
    """The shipped task file of ``task``."""
    if task not in TASKS:
        raise ConfigError(f"task: {task!r} is not one of {', '.join(TASKS)}")
    return shipped_task_file(task)


def load_task_file(source: str | Path | Mapping[str, Any]) -> TaskFile:
    """Read and validate a task file: ``task``, ``learner`` (a shipped configuration's name,
    a path relative to the file, or a mapping) and the task's ``settings``."""
    base = Path(".")
    if isinstance(source, Mapping):
        data: Any = source
        where = "task file"
    else:
        path = Path(source)
        base = path.parent
        where = str(path)
        data = read_yaml_mapping(path)
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping at the top level")
    unknown = sorted(set(data) - {"task", "learner", "settings"})
    if unknown:
        raise ConfigError(f"{where}: {unknown[0]}: unknown key (known: task, learner, settings)")
    task = data.get("task")
    if task not in TASKS:
        raise ConfigError(f"{where}: task: {task!r} is not one of {', '.join(TASKS)}")
    learner_src = data.get("learner")
    try:
        if isinstance(learner_src, Mapping):
            learner = load_config(learner_src)
        elif isinstance(learner_src, str):
            candidate = base / learner_src
            learner = load_config(candidate if candidate.suffix else shipped_learner(learner_src))
        else:
            raise ConfigError("learner: a configuration name, a path or a mapping is needed")
        settings = build_dataclass(_TASK_CONFIGS[task], data.get("settings") or {}, "settings")
        settings.check("settings", len(learner.inputs))
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from exc
    return TaskFile(task, learner, settings)


def make_task(tf: TaskFile) -> KheperaAvoidance | CartPoleBalance | DCMotorTracking:
    """The task object of a task file."""
    return _TASK_CLASSES[tf.task](tf.settings)
