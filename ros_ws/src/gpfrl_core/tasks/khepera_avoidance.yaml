# The Khepera III obstacle-avoidance task of the learning node (section 6.2.2).
# `learner` names a configuration shipped in learners/ (or a path next to this file, or a
# mapping); `settings` are the task's (gpfrl_core.tasks.KheperaTaskConfig).
# Default (issue 14): the variant that holds best in generated worlds it was not tuned in
# (benchmarks/khepera_learning.md). tasks/khepera_progress.yaml, the default before it, with
# these named changes, each measured on the tuning split:
# - clustering: max -- a region reads the largest of its sensors (each times
#   (90 - angle) / 90) instead of eq. 6.3's weighted mean, which dilutes a thin pole or a
#   box corner seen by one sensor below the collision threshold;
# - regions ahead, behind and 45 degrees to each side (not 90): an obstacle ahead and to one
#   side punishes the agent turning toward it;
# - hold: 0.9 -- a region keeps max(new, 0.9 x previous): an obstacle that slips between two
#   sensors' cones as the robot closes in stays seen for about half a second;
# - the learner learners/khepera_reflex.yaml: the declared turn-right prior held fixed;
# - circling: 4 -- a turn kept up for seconds (the wheel speeds' signed turn averaged over
#   about 5 s) costs the agent of the side turned toward: small loops between a few obstacles
#   no longer pay their progress reward;
# - loop_flip: 2 in loop_window: 40 s -- the handedness switch, declared prior knowledge: after
#   two full turns one way within 40 s (the reported wheel speeds' heading) the task mirrors
#   left and right for the learner until the next such loop, so that a table circling a
#   pocket with the obstacles on one side follows them on the other and takes the gap it kept
#   passing (docs/gpfrl.md, "A reactive table circles a pocket with one hand");
# - saturation: scale, near_slow: 0.8 from near_onset: 0.03 -- the slowed approach: eq. 6.7's
#   wheels held to the maximum by one factor (the turn a table asks for kept; appendix D clips
#   each wheel), and their forward part scaled down to a fifth as the nearest region ahead
#   closes from 0.03 (about 8 cm) to the threshold, declared prior knowledge, so that the
#   table's first reaction to a weak reading moves the wheels (docs/gpfrl.md, "Full speed into
#   what one sensor barely sees").
# tasks/khepera_printed.yaml is appendix D as printed.
task: khepera_avoidance
learner: khepera_reflex
settings:
  regions_deg: [0.0, 180.0, 45.0, -45.0]   # front, back, front-left, front-right
  clustering: max              # eq. 6.3: angle_weighted (appendix D: mean)
  hold: 0.9
  threshold: 0.15              # a region at or above it is a collision (-1 for its agent)
  reward: per_region           # appendix D
  progress: 0.2                # + 0.2 x forward speed / max per step: travelling pays
  circling: 4.0                # - 4 x |averaged turn| for the agent of the side turned to
  loop_flip: 2.0               # full turns one way that switch the learner's left and right
  loop_window: 40.0            # s, the window of those turns
  saturation: scale            # eq. 6.7's wheels scaled to the maximum (appendix D: clip)
  near_slow: 0.8               # forward part x (1 - 0.8 ramp), ramp 0 -> 1 as the nearest
  near_onset: 0.03             #   region ahead reads from 0.03 to the threshold
  max_wheel_speed: 0.0833      # m/s: appendix D's 12000 firmware units
  output_scale: 12000.0        # appendix D's gain: wheels = u / 12000 * max_wheel_speed
