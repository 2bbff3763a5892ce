# Cart-pole: GPFRL made to learn from scratch (benchmarks/cartpole.py variant `improved`).
# Appendix B's learner (learners/cartpole_appendix_b.yaml: degrees, Table 6.6's centres, MIN T-norm, signed
# S, alpha 100 instead of 45) with these named changes:
# - the failure is credited to the state that failed (credit.state: previous, critic.terminal:
#   td) instead of to the reset state;
# - the critic steps in the TD direction (critic.direction: td), beta 0.5;
# - a plain bounded actor step (actor.gradient: one) instead of (1/rho) e^-w, which is
#   infinite at w = 0 for the signed S;
# - eligibility traces over recent rules, lambda 0.8 (credit.rule_trace);
# - the exploration the actor took is its credit (actor.action_credit: noise);
# - exploration that fades where the critic predicts no failure
#   (exploration.width: predicted_failure, sigma0 0.3).
inputs:
  - name: x
    mfs: [{shape: left, centre: -1.5, sigma: 0.93}, {shape: right, centre: 1.5, sigma: 0.93}]
  - name: x_dot
    mfs: [{shape: left, centre: -0.5, sigma: 0.31}, {shape: right, centre: 0.5, sigma: 0.31}]
  - name: theta
    scale: 57.29577951308232
    mfs: [{shape: left, centre: -1.8, sigma: 1.12}, {shape: right, centre: 1.8, sigma: 1.12}]
  - name: theta_dot
    scale: 57.29577951308232
    mfs: [{shape: left, centre: -0.5, sigma: 0.31}, {shape: right, centre: 0.5, sigma: 0.31}]
agents: [force]
firing: {tnorm: min, floor: 1.0e-6}
actor:
  alpha: 100.0
  s_function: signed
  gradient: one
  trace: none
  clamp: [-10.0, 10.0]
  action_credit: noise
critic: {beta: 0.5, gamma: 0.98, direction: td, clamp: null, terminal: td}
credit: {state: previous, rule_trace: 0.8}
exploration: {width: predicted_failure, sigma0: 0.3}
selection: {kind: signed, gain: 10.0, limit: 10.0}
