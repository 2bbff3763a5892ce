# Khepera III obstacle avoidance: the learning node's default until issue 14 (measured by
# `make demo` and benchmarks/khepera_learning.py as the `progress` variant).
# learners/khepera_improved.yaml with a progress reward, eq. 6.3's averaged regions at 0, 180
# and +-90 degrees. It roams in the shipped worlds, but in generated worlds it was not tuned in
# it meets issue 14's goal in a third of the runs (benchmarks/khepera_learning.md);
# tasks/khepera_avoidance.yaml is the default now.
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
