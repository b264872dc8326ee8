# Simulator node defaults; `simulator --help` lists the same.
simulator:
  ros__parameters:
    # robot: 'a', 'b', 'c', or the absolute path of a robot file (docs/your_robot.md)
    robot: a
    # 'lockstep': one control period per command; 'realtime': wall-clock physics
    mode: lockstep
    # simulated s per command in lockstep
    control_period: 0.2
    # physics rate in Hz (0 = the robot's own: 240 for A and B, 120 for C)
    physics_hz: 0.0
    # servo speed limit in rad/s (0 = the robot's default)
    servo_speed: 0.0
    # seed of the start pose
    seed: 0
    # randomized robot (btac_ros/robots/variants.py): 0 = as built; seeds 1000 and up are held out for measurement
    variant: 0
    # a held-out variant (1000 and up) with every range widened K times: out of distribution (1 = as drawn)
    variant_scale: 1.0
    # realtime: joint_states and encoder rate in Hz
    publish_rate: 50.0
    # emulated counter width of wheel_encoder: 16 or 32
    encoder_bits: 32
    # lockstep: wall-clock s between re-publications of the last observation when idle
    idle_republish: 0.5
    # joint position indices of the start pose at the next ~/reset (empty: drawn with the seed) [live]
    start_index: []
    # publish camera/image_raw and camera/camera_info of a fixed camera over a marked floor area (rendered only while subscribed)
    camera: false
    # the marked area x0, y0, x1, y1 (m): floor markers at its corners, the camera over it
    camera_area: [-0.15, -0.3, 0.65, 0.3]
    # camera: carry the robot back to the area centre when it has left the area, between two control periods
    carry_back: true
    # camera: log the body's true position per observation (stamp_ns,x,y); '' = none
    truth_csv: ''
    # 'feetech' or 'dynamixel': the robot's servos on a serial bus on a pty (ids 1..N) and its wheel as a serial counter on a second pty, for servo_driver, instead of joint_states (realtime mode); '' = off
    bus: ''
    # bus: a symlink to make to the bus's pty ('' = none; the log names the pty)
    bus_port: ''
    # bus: a symlink to make to the wheel counter's pty
    encoder_port: ''
