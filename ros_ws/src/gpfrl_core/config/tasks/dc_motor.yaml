# The DC-motor task of the learning node (section 6.3.2): the learner of config/dc_motor.yaml,
# inputs error and error rate in degrees, failure from IAE/ITAE (eq. 6.23-6.25), +-24 V.
task: dc_motor
learner: dc_motor
settings: {iae_base: 1.8, iae_jump_div: 2000.0, itae_div: 10.0, rate_gain: 1.0, voltage_max: 24.0}
