# The Khepera III obstacle-avoidance task of the learning node (section 6.2.2).
# `learner` names a configuration shipped in learners/ (or a path next to this file, or a
# mapping); `settings` are the task's (gpfrl_core.tasks.KheperaTaskConfig).
# Default: learners/khepera_improved.yaml with a progress reward, the variant that roams;
# tasks/khepera_printed.yaml is appendix D as printed.
task: khepera_avoidance
learner: khepera_improved
settings:
  clustering: angle_weighted   # eq. 6.3 (appendix D: mean)
  threshold: 0.15              # a region at or above it is a collision (-1 for its agent)
  reward: per_region           # appendix D
  progress: 0.2                # + 0.2 x forward speed / max per step: travelling pays
  turning: 0.0
  stall: 0.0                   # off. 1: -1 for the forward (backward) agent when the wheels
                               # report under stall_ratio of the commanded speed; fewer stalled
                               # minutes but more collisions late (benchmarks/khepera_learning.py)
  stall_ratio: 0.25
  max_wheel_speed: 0.0833      # m/s: appendix D's 12000 firmware units
  output_scale: 12000.0        # appendix D's gain: wheels = u / 12000 * max_wheel_speed
