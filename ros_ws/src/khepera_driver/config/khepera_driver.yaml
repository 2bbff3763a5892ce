# Parameters of the khepera_driver node, with their defaults (all read-only: set them at start).
#
#     ros2 run khepera_driver khepera_driver --ros-args --params-file <this file>
#     tools/ros2run khepera_driver khepera_driver --ros-args -p port:=/dev/ttyUSB0
#
# Numbers are SI (m, m/s, s) except where the firmware's own units are named. Floating-point
# parameters accept integers too (rate_hz: 20). `/**` applies the file to the node whatever its
# name and namespace.
/**:
  ros__parameters:
    # Serial port or pyserial URL: /dev/rfcomm0 (Bluetooth, `rfcomm bind`), /dev/ttyUSB0
    # (USB-serial cable), socket://host:port (a serial-to-TCP bridge), a pseudo-terminal.
    # A symlink works, and is followed again at each reconnection.
    port: /dev/rfcomm0
    # Baud rate; the link is 8N1 without flow control. The Khepera III talks at 115200.
    baud: 115200
    # Cycles per second. Each cycle reads the IR readings (N), the wheel speeds (E) and, with
    # odometry, the wheel positions (R), publishes them, and sends the wheel command (D): three
    # or four round trips, one after the other unless max_in_flight pipelines them.
    rate_hz: 20.0
    # Seconds without a wheel command (wheel_cmd or cmd_vel) before the wheels are stopped.
    command_timeout: 0.5
    # Seconds to wait for each reply before the request counts as timed out. After a timeout
    # (or a bad reply) the next request first waits until the line is quiet this long, so a
    # late reply is dropped, never taken as the next request's.
    request_timeout: 0.25
    # Times a timed-out or malformed request is sent again (after flushing the input).
    retries: 1
    # m/s: a command whose faster wheel exceeds this is scaled down, both wheels by one factor
    # (the turn kept).
    # (The firmware's regulated maximum is 43000 units: 0.299 m/s before firmware 3.0,
    # 0.197 m/s from 3.0 on; the dissertation drove at up to 12000 units, about 0.083 m/s.)
    max_wheel_speed: 0.2
    # Raw IR reading that ir/proximity maps to 1.0 (raw / ir_full_scale, clamped to [0, 1]);
    # the dissertation normalises by 4000.
    ir_full_scale: 4000.0
    # Firmware speed units per mm/s. 0: chosen from the firmware version the B command
    # reports (before 3.0: 144.01; 3.0 and later: 218.72).
    speed_factor: 0.0
    # m between the wheels, for cmd_vel: left = v - w * wheel_base / 2, right = v + w * wheel_base / 2.
    wheel_base: 0.08841
    # m, wheel radius (41 mm wheels): the wheel angular speeds (rad/s) on joint_states and the
    # commanded ones on /diagnostics. The learning node converts back with the robot's radius.
    wheel_radius: 0.0205
    # Frame id of the IR sensor <name> (back_left, ..., ground_left) is <prefix><name>.
    ir_frame_prefix: ir_
    # Frame of the body: ir/proximity's frame and odom's child frame (REP-105).
    base_frame: base_link
    # true: each cycle also reads the wheel positions (R, encoder pulses; with pipelining, with
    # every E) and publishes the dead-reckoned pose on odom (nav_msgs/Odometry) and
    # odom -> base_link on /tf. One more round trip a cycle when max_in_flight is 1.
    odometry: true
    # Frame of odom: its origin is where the robot stood when the driver first read R.
    odom_frame: odom
    # true: odom -> base_link on /tf (with odometry) and, once, latched, the sensors' poses on
    # the body, base_link -> ir_<name>, on /tf_static.
    publish_tf: true
    # Encoder pulses per wheel turn (2764 on older firmware: 0.047 mm of travel a pulse).
    encoder_pulses_per_turn: 2764.0
    # m^2 per m: the variance of each wheel's travel error grows by this per metre it travels
    # (odom's pose covariance; 1e-4 is a 1 cm sd after 1 m).
    travel_variance: 0.0001
    # s: after a link fault the port is reopened after 0.1 s, then 0.2, 0.4, ... up to this.
    reconnect_max_interval: 2.0
    # true: wait for the controller. The first cycle starts once wheel_cmd or cmd_vel has a
    # publisher and ir/proximity a matched subscriber; after each reading D is sent when the command answering it arrives (a
    # wheel_cmd carrying the reading's stamp; one answering an earlier reading is refused; a
    # stop after command_timeout), then the next cycle starts. With the simulator's
    # step_on_request this makes a run deterministic; on the real robot the wheels keep the
    # previous command while the controller thinks.
    lockstep: false
    # Requests on their way at once. 1: each request waits for its reply (N, E, R, D: four round
    # trips a cycle; over Bluetooth's 100-150 ms that is about 2 cycles/s). More: requests are
    # pipelined, written without waiting and their replies matched in order; each reading is
    # published as soon as its reply comes, each wheel command is sent as soon as it arrives.
    # At 20 Hz and 150 ms round trips about 9 are on their way; 12 leaves room for jitter.
    # Needs lockstep false.
    max_in_flight: 1
    # Read the wheel speeds (E) every this many cycles (fewer requests on a slow link).
    speeds_every: 1
    # Where the stamps come from. host: the node's clock when each request was sent. robot:
    # the N reply's time stamp (ms), and the speeds and positions of its cycle get the same;
    # the simulator's is its simulated time, so with use_sim_time every stamp of a simulated
    # graph is on /clock's time. auto: robot when use_sim_time is true, else host (the real
    # robot's counter is not a clock to rely on).
    stamp_source: auto
