# Parameters of the dc_motor_sim node (gpfrl_sim), with their defaults (all read-only: set them
# at start): the geared DC motor and lever, dc_motor/voltage (V) and dc_motor/reset in,
# dc_motor/state and the square-wave dc_motor/reference out.
#
#     ros2 run gpfrl_sim dc_motor_sim --ros-args --params-file <this file> -p lockstep:=true
#
# `/**` applies the file to the node whatever its name and namespace. Like every node it also has the
# rclpy parameters use_sim_time (false) and start_type_description_service (true).
/**:
  ros__parameters:
    # true: every command received advances the plant exactly one step (control_every Euler
    # steps) and publishes one state (plant.launch.py sets it); false: real time.
    lockstep: false
    # Simulated seconds per wall second in real-time mode. > 0.
    real_time_factor: 1.0
    # State messages per wall second in real-time mode. > 0.
    rate: 50.0
    # Publish the plant's time on /clock.
    publish_clock: false
    # Plant Euler steps (of tau) per step, one voltage held over them. >= 1.
    control_every: 10
    # Euler step, s. > 0.
    tau: 1.0e-05
    # Motor turns per output turn. > 0.
    gear_ratio: 40.0
    # Voltage limit, V: commands are clamped to +-this. > 0.
    v_max: 24.0
    # Reference level, rad (pi/2), inverted from one segment to the next.
    reference_amplitude: 1.5707963267948966
    # Seconds per reference segment (a whole number of steps). > 0. dc_motor/reset (a failure)
    # puts the lever back at rest at 0 and restarts the current segment.
    reference_period: 1.5
    # Lockstep: publish the initial state (which starts the run) once dc_motor/state and
    # dc_motor/reference have this many subscribers (the learner, a recorder); 0: at once. >= 0.
    start_subscribers: 0
