# Khepera III obstacle avoidance made to roam (the learning node's default for the Khepera
# task; measured by `make demo` and benchmarks/khepera_learning.py). Appendix D's learner
# (learners/khepera_appendix_d.yaml) with these named changes:
# - membership functions rescaled to where the IR readings change: far below 0.02, near above
#   0.2 (appendix D's 0.2 / 0.4 both lie within the last 3 cm before contact, where the robot
#   can no longer turn away);
# - the critic steps in the TD direction (critic.direction: td): the printed step climbs under a
#   -1 failure reward;
# - the bounded actor step dS/dw (actor.gradient: s_derivative) instead of (1/rho) e^-w;
# - the reinforcement credited to the rules the action was chosen in (credit.state: previous);
# - declared prior knowledge (reported as such): turn right when the front is near (weight +1),
#   which breaks the tie between the turning agents that per-region rewards leave (the rocking
#   of docs/gpfrl.md#per-region-reward-tie-between-the-turning-agents). The task file adds a progress reward (tasks/khepera_avoidance.yaml).
inputs:
  - name: front
    mfs: &far_near
      - {shape: left, centre: 0.02, sigma: 0.04}
      - {shape: right, centre: 0.2, sigma: 0.08}
  - {name: back, mfs: *far_near}
  - {name: left, mfs: *far_near}
  - {name: right, mfs: *far_near}
agents: [forward, backward, turn_left, turn_right]
firing: {tnorm: product}
actor:
  alpha: 7.0
  s_function: logistic
  gradient: s_derivative
  clamp: [-5.0, 5.0]
  prior:
    - {input: front, mf: 1, agent: turn_right, weight: 1.0}
critic: {beta: 0.03, gamma: 0.95, direction: td, clamp: [-10.0, 10.0]}
credit: {state: previous}
exploration: {width: none}
selection:
  kind: behaviour_mix
  behaviours: [[2.5, 2.5], [-1.0, -1.0], [-1.0, 1.0], [1.0, -1.0]]
  gain: 12000.0
