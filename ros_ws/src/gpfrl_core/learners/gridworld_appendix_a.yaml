# Grid world (section 6.2.1.2, Table 6.1), GPFRL as appendix A programs it.
# Appendix A's "boxes" observation (X = one-hot of the cell) is two inputs, row m and column n
# (1-based), each with ten centre Gaussians at 1..10 of sd 0.02: the grade of a neighbouring
# cell, exp(-1250), underflows to 0, so the 100 product rules are exactly one-hot (rule j is
# cell j + 1 of eq. 6.2, row-major as appendix A's stidx).
# Four agents (appendix A's action order); rho = logsig(w) alone; the actor step carries
# appendix A's factor (1/rho) e^-w sum_j logsig(w); no clamps (appendix A has none).
# Noise: N(0, 2 logsig(p) - 1) clipped to +-1; a unique maximum of P + eta of at least
# epsilon is taken, anything else picks a random direction.
# Critic: appendix A's v -= beta * gamma * rbar * X, i.e. the printed direction with
# beta' = beta * gamma = 0.005 * 0.95. alpha: Table 6.1 and appendix A's `Alpha = 0.003`
# (its update line reads a lowercase `alpha`, see benchmarks/gridworld.md).
# The loop (benchmarks/gridworld_loop.py) credits the cell the move was made from and computes
# its prediction before the move, as appendix A does; rewards are per agent.
inputs:
  - name: row
    mfs:
      - {shape: centre, centre: 1, sigma: 0.02}
      - {shape: centre, centre: 2, sigma: 0.02}
      - {shape: centre, centre: 3, sigma: 0.02}
      - {shape: centre, centre: 4, sigma: 0.02}
      - {shape: centre, centre: 5, sigma: 0.02}
      - {shape: centre, centre: 6, sigma: 0.02}
      - {shape: centre, centre: 7, sigma: 0.02}
      - {shape: centre, centre: 8, sigma: 0.02}
      - {shape: centre, centre: 9, sigma: 0.02}
      - {shape: centre, centre: 10, sigma: 0.02}
  - name: column
    mfs:
      - {shape: centre, centre: 1, sigma: 0.02}
      - {shape: centre, centre: 2, sigma: 0.02}
      - {shape: centre, centre: 3, sigma: 0.02}
      - {shape: centre, centre: 4, sigma: 0.02}
      - {shape: centre, centre: 5, sigma: 0.02}
      - {shape: centre, centre: 6, sigma: 0.02}
      - {shape: centre, centre: 7, sigma: 0.02}
      - {shape: centre, centre: 8, sigma: 0.02}
      - {shape: centre, centre: 9, sigma: 0.02}
      - {shape: centre, centre: 10, sigma: 0.02}
agents: [north, east, south, west]
firing: {tnorm: product}
actor:
  alpha: 0.003
  s_function: logistic
  gradient: sum_s
  clamp: null
critic: {beta: 0.00475, gamma: 0.95, direction: printed, clamp: null, terminal: code}
credit: {state: observed}
exploration: {width: appendix_a, clip: 1.0}
selection: {kind: argmax_threshold, epsilon: 0.01}
