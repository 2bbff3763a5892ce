# Cart-pole balancing, as appendix B programs it (Tables 6.6 and 6.7).
# Inputs x (m), x_dot (m/s), theta, theta_dot; two membership functions each, the negative
# centre a left shoulder and the positive one a right shoulder (appendix B's gaussian2),
# sd = SIGMA * centre. The appendix does not give SIGMA; Table 6.6's sds (0.93 for a centre
# of 1.5) give SIGMA = 0.62. theta and theta_dot are fuzzified in degrees (scale 57.2958):
# under radians the +-1.8 centres barely change the memberships within +-12 deg. Table 6.6's
# +-0.5 theta_dot centres are used (the code has +-0.05).
# One agent, signed S-function, force = 10 (P + noise) N, noise N(0, 1/(1+e^(2p)))/10.
# The MIN T-norm with a 1e-6 floor, weights clamped to +-10, appendix B's trace.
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
  alpha: 45.0
  s_function: signed
  gradient: code
  trace: appendix_b
  clamp: [-10.0, 10.0]
critic: {beta: 2.0e-6, gamma: 0.98, direction: printed, clamp: null, terminal: code}
exploration: {width: appendix_b, scale: 0.1}
selection: {kind: signed, gain: 10.0, limit: 10.0}
