# DC-motor position control that learns (benchmarks/dc_motor.py variant `prior_strict`; the
# task file tasks/dc_motor.yaml, with its stricter ITAE limit itae_div 20, uses it). Appendix C's
# learner (learners/dc_motor_appendix_c.yaml: inputs, rules, bang-bang +-24 V, which does not
# learn) with these named changes:
# - a declared prior table (actor.prior): w = +-0.5 by the sign of each rule's error, i.e. push
#   towards the reference (Table 6.9's a-priori knowledge; docs/gpfrl.md, "Declared prior
#   knowledge");
# - the actor is credited with the voltage it applied (actor.action_credit: sign, eta = +-1),
#   over a 0.99 trace of the rules the actions were chosen in (credit: rule_trace 0.99,
#   state previous);
# - fuzzy basis functions (firing.normalise, eq. 5.6), alpha 0.1, |w| <= 5, the plain factor of
#   this step (trace: none) and no critic (beta 0).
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
firing: {tnorm: product, normalise: true}
actor:
  alpha: 0.1
  s_function: logistic
  gradient: code
  trace: none
  clamp: [-5.0, 5.0]
  action_credit: sign
  # w = +-0.5 by the sign of the rule's error: push towards the reference
  prior:
    - {input: error, mf: 0, agent: positive_voltage, weight: -0.5}
    - {input: error, mf: 1, agent: positive_voltage, weight: -0.5}
    - {input: error, mf: 2, agent: positive_voltage, weight: -0.5}
    - {input: error, mf: 3, agent: positive_voltage, weight: 0.5}
    - {input: error, mf: 4, agent: positive_voltage, weight: 0.5}
    - {input: error, mf: 5, agent: positive_voltage, weight: 0.5}
critic: {beta: 0.0, gamma: 0.95, direction: printed, td_form: appendix_c, clamp: null, terminal: td}
credit: {rule_trace: 0.99, state: previous}
exploration: {width: none}
selection: {kind: bang_bang, threshold: 0.5, low: -24.0, high: 24.0}
