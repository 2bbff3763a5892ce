# DC-motor position control, as appendix C programs it (section 6.3.2, Tables 6.11-6.13).
# Inputs: the error e = theta_ref - theta in degrees (6 MFs, Table 6.11) and its rate
# (5 MFs, Table 6.12; appendix C: 10000 x the difference of e over one plant step of 1e-5 s,
# limited to +-0.1 deg before scaling: units of 10 deg/s; the task, tasks/dc_motor.yaml,
# takes it from the output speed). 6 x 5 = 30 rules by product (appendix C's MUL), the error
# varying slowest in the rule index (the core's order; appendix C loops the rate outermost).
# Error MFs: shoulders at -85 and +85, centres between them (CFuzzy::Fuzzy_G). The sds of the
# two small-error MFs are appendix C's 5, not Table 6.11's 14. Rate MFs: all plain Gaussians,
# no shoulders (the code shoulders the error only).
# One agent: +24 V if P > 0.5 else -24 V (get_action). alpha 7, beta 1, gamma 0.95
# (Table 6.13); appendix C's TD error r + gamma (p - p_old), p = 0 on a failure with p_old kept
# (terminal: td); v -= beta rbar M (printed); the actor factor (1/rho) e^-w taken from the
# previous step (upd_trace) and zeroed on a failure (reset_traces): trace appendix_b. No
# clamps on w or v; appendix C clamps the S input to +-50 (the core's logistic is exact
# there). No exploration noise: appendix C's random(range) only seeds Crl_prob, which
# get_prob overwrites; a uniform term on P is the benchmark's noise_range option.
inputs:
  - name: error
    mfs:
      - {shape: left, centre: -85.0, sigma: 18.0}
      - {shape: centre, centre: -52.0, sigma: 14.0}
      - {shape: centre, centre: -16.5, sigma: 5.0}
      - {shape: centre, centre: 16.5, sigma: 5.0}
      - {shape: centre, centre: 52.0, sigma: 14.0}
      - {shape: right, centre: 85.0, sigma: 18.0}
  - name: error_rate
    mfs:
      - {shape: centre, centre: -70.0, sigma: 15.0}
      - {shape: centre, centre: -35.0, sigma: 15.0}
      - {shape: centre, centre: 0.0, sigma: 15.0}
      - {shape: centre, centre: 35.0, sigma: 15.0}
      - {shape: centre, centre: 70.0, sigma: 15.0}
agents: [positive_voltage]
firing: {tnorm: product}
actor:
  alpha: 7.0
  s_function: logistic
  gradient: code
  trace: appendix_b
  clamp: null
critic: {beta: 1.0, gamma: 0.95, direction: printed, td_form: appendix_c, clamp: null, terminal: td}
exploration: {width: none}
selection: {kind: bang_bang, threshold: 0.5, low: -24.0, high: 24.0}
