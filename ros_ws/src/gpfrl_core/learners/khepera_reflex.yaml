# Khepera III obstacle avoidance with a turning reflex, the default (issue 14; measured by
# benchmarks/khepera_learning.py, docs/gpfrl.md, "Turning agents collapse when the robot faces an obstacle symmetrically"). The learner of
# khepera_improved.yaml (its rescaled membership functions, TD critic, bounded actor step,
# credit to the rules the action was chosen in) with one change of its own:
# - declared prior knowledge held fixed (actor.prior[].fixed): "turn right when the front is
#   near" (weight +1, as khepera_improved declares it) is a reflex that learning never lowers.
#   Learned, it collapses wherever the robot faces an obstacle symmetrically (a wall head on,
#   a doorway: every turning agent is punished by its own region), and the robot rocks there.
# The inputs are the task's regions ahead, behind and 45 degrees to each side
# (tasks/khepera_avoidance.yaml, the default).
inputs:
  - name: front
    mfs: &far_near
      - {shape: left, centre: 0.02, sigma: 0.04}
      - {shape: right, centre: 0.2, sigma: 0.08}
  - {name: back, mfs: *far_near}
  - {name: front_left, mfs: *far_near}
  - {name: front_right, mfs: *far_near}
agents: [forward, backward, turn_left, turn_right]
firing: {tnorm: product}
actor:
  alpha: 7.0
  s_function: logistic
  gradient: s_derivative
  clamp: [-5.0, 5.0]
  prior:
    - {input: front, mf: 1, agent: turn_right, weight: 1.0, fixed: true}
critic: {beta: 0.03, gamma: 0.95, direction: td, clamp: [-10.0, 10.0]}
credit: {state: previous}
exploration: {width: none}
selection:
  kind: behaviour_mix
  behaviours: [[2.5, 2.5], [-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0]]
  gain: 12000.0
