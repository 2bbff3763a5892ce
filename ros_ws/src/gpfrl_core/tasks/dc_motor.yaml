# The DC-motor task of the learning node and of benchmarks/dc_motor.py (section 6.3.2): the
# learner of learners/dc_motor_improved.yaml (the benchmark's variant `prior_strict`; appendix C
# as printed, learners/dc_motor_appendix_c.yaml, does not learn: tasks/dc_motor_printed.yaml);
# per controller sample (one plant state per period s): error = reference - angle in degrees,
# error rate = -(the reported shaft speed) / rate_unit (units of 10 deg/s, limited to
# +-rate_limit), IAE/ITAE failure (eq. 6.23-6.25: IAE_max = iae_base + delta^2 / iae_jump_div,
# ITAE_max = IAE_max / itae_div, here 20: twice as strict as eq. 6.24's 10; fail_on_both: the
# text's "and" instead of the code's "or"), +-voltage_max V. docs/gpfrl.md ("DC motor") gives
# the reading and the protocol (a failure resets the plant: dc_motor/reset).
task: dc_motor
learner: dc_motor_improved
settings: {period: 1.0e-4, rate_unit: 10.0, rate_limit: 1000.0, iae_base: 1.8,
           iae_jump_div: 2000.0, itae_div: 20.0, fail_on_both: false, voltage_max: 24.0}
