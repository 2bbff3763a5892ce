# The DC-motor task as section 6.3.2 and appendix C print it: the learner of
# learners/dc_motor_appendix_c.yaml (which does not learn: docs/gpfrl.md, "DC motor actor
# ignores the applied voltage") and eq. 6.24's ITAE limit (itae_div 10). The settings are those
# of tasks/dc_motor.yaml, the default, which uses learners/dc_motor_improved.yaml instead.
task: dc_motor
learner: dc_motor_appendix_c
settings: {period: 1.0e-4, rate_unit: 10.0, rate_limit: 1000.0, iae_base: 1.8,
           iae_jump_div: 2000.0, itae_div: 10.0, fail_on_both: false, voltage_max: 24.0}
