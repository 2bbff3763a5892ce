# Windy (stochastic) grid world (section 6.2.1.3, Table 6.2): as gridworld_appendix_a.yaml with
# alpha = 0.00025, beta = 0.005 (beta' = beta * gamma) and epsilon = 0.2. Appendix A has no
# code for this variant; the plant moves randomly 20 % of the time.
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
  alpha: 0.00025
  s_function: logistic
  gradient: sum_s
  clamp: null
critic: {beta: 0.00475, gamma: 0.95, direction: printed, clamp: null, terminal: code}
credit: {state: observed}
exploration: {width: appendix_a, clip: 1.0}
selection: {kind: argmax_threshold, epsilon: 0.2}
