# Parameters of the cartpole_sim node (gpfrl_sim), with their defaults (all read-only: set them
# at start): the cart-pole plant, cartpole/force (N) in, cartpole/state out.
#
#     ros2 run gpfrl_sim cartpole_sim --ros-args --params-file <this file> -p lockstep:=true
#
# `/**` applies the file to the node whatever its name and namespace. Like every node it also has the
# rclpy parameters use_sim_time (false) and start_type_description_service (true).
/**:
  ros__parameters:
    # true: every command received advances the plant exactly one step and publishes one state
    # (learning over topics as fast as the controller goes; plant.launch.py sets it);
    # false: real time, at real_time_factor, holding the last command.
    lockstep: false
    # Simulated seconds per wall second in real-time mode. > 0.
    real_time_factor: 1.0
    # State messages per wall second in real-time mode. > 0.
    rate: 50.0
    # Publish the plant's time on /clock.
    publish_clock: false
    # Euler step, s (one plant step). > 0.
    tau: 0.02
    # Force limit, N: commands are clamped to +-this. > 0.
    force_max: 10.0
    # Uniform random offset +-this on every state component at each reset (0: start at rest,
    # upright). >= 0.
    reset_spread: 0.0
    # Seed of the reset offsets.
    seed: 0
