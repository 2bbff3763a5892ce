# Cart-pole: GPFRL learning from scratch in a few tens of trials (benchmarks/cartpole.py variant
# `refined`, the learner of tasks/cartpole.yaml). learners/cartpole_improved.yaml (zero initial
# weights, no prior knowledge) with these named changes:
# - the fuzzy basis functions of eq. 5.6 (firing.normalise: M_j / sum M_j) for the actor, the
#   critic and the traces alike, so P is the weighted mean of eq. 5.4 and each rule's credit its
#   share of the firing;
# - theta_dot fuzzified by three functions, N, Z and P, centres -10, 0, +10 deg/s, sd 8 deg/s
#   (24 rules), instead of two at +-0.5 deg/s, which only tell the sign: the critic then sees
#   how fast the pole falls;
# - x's centres at +-1 m, sd 0.8 (instead of +-1.5, sd 0.93): the cart is told apart from the
#   centre sooner;
# - gamma 0.995 (a horizon of about 200 steps, 4 s: the cart's slow drift to the end of the
#   track is predicted), beta 1.5;
# - sigma0 0.4 (the widest exploration, where the critic predicts failure).
# Tuned on seeds 1000-1159 (benchmarks/cartpole.md); evaluated on seeds 0-99.
inputs:
  - name: x
    mfs: [{shape: left, centre: -1.0, sigma: 0.8}, {shape: right, centre: 1.0, sigma: 0.8}]
  - name: x_dot
    mfs: [{shape: left, centre: -0.5, sigma: 0.31}, {shape: right, centre: 0.5, sigma: 0.31}]
  - name: theta
    scale: 57.29577951308232
    mfs: [{shape: left, centre: -1.8, sigma: 1.12}, {shape: right, centre: 1.8, sigma: 1.12}]
  - name: theta_dot
    scale: 57.29577951308232
    mfs:
      - {shape: left, centre: -10.0, sigma: 8.0}
      - {shape: centre, centre: 0.0, sigma: 8.0}
      - {shape: right, centre: 10.0, sigma: 8.0}
agents: [force]
firing: {tnorm: min, floor: 1.0e-6, normalise: true}
actor:
  alpha: 100.0
  s_function: signed
  gradient: one
  trace: none
  clamp: [-10.0, 10.0]
  action_credit: noise
critic: {beta: 1.5, gamma: 0.995, direction: td, clamp: null, terminal: td}
credit: {state: previous, rule_trace: 0.8}
exploration: {width: predicted_failure, sigma0: 0.4}
selection: {kind: signed, gain: 10.0, limit: 10.0}
