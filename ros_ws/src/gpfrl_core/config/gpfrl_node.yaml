# Parameters of the gpfrl_node node (gpfrl_core), with their defaults (read at start).
#
#     ros2 run gpfrl_core gpfrl_node --ros-args --params-file <this file> -p task:=cartpole
#     tools/ros2run gpfrl_core gpfrl_node --ros-args --params-file <this file>
#
# A ROS parameter file, the only kind under config/: learner configurations are under
# learners/, task files under tasks/ (which `task_file` names). `/**` applies the file to the node
# whatever its name and namespace. Like every node it also has the
# rclpy parameters use_sim_time (false) and start_type_description_service (true).
/**:
  ros__parameters:
    # The task: khepera_avoidance (ir/proximity in, wheel_cmd out), cartpole
    # (cartpole/state in, cartpole/force out) or dc_motor (dc_motor/state and
    # dc_motor/reference in, dc_motor/voltage out).
    task: khepera_avoidance
    # Task file (YAML): the learner configuration and the task's own settings. Empty: the
    # shipped share/gpfrl_core/tasks/<task>.yaml. Its task must be `task`.
    task_file: ""
    # true: learn online (critic and actor updates, exploration); false: freeze the policy and
    # only exploit it (a policy learned in the simulator, on the real robot).
    learning: true
    # The learned policy (.npz): loaded at start when it exists, saved there (atomically) every
    # save_period seconds and on shutdown. Empty: $ROS_HOME/gpfrl/<task>_policy.npz
    # (~/.ros/gpfrl/... when ROS_HOME is not set). With learning false it must exist and hold
    # a trained, finite policy, and it is never written; with learning true it must be
    # writable. Either is checked at start (exit 2 otherwise).
    policy_file: ""
    # Seconds between saves of the policy; 0: on shutdown only.
    save_period: 30.0
    # Seed of the learner (exploration); -1: the configuration's own.
    seed: -1
    # Seconds between gpfrl/rule_table messages (the rule-action probabilities); 0: never.
    table_period: 1.0
    # khepera_avoidance: the robot's wheel limit in m/s (give the driver's max_wheel_speed): a
    # faster command is scaled down as the driver scales it, both wheels by one factor, so that
    # the learner credits the command the robot gets. 0: the task file's robot_limit (none).
    max_wheel_speed: 0.0
