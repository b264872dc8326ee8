# Learner node defaults; `learner --help` lists the same.
# [live]: settable while running.
#
# The rates below are the paper's (sec. 5), `btac robot --settings paper`. Start a real robot
# with them: they are what the paper ran on its hobby-servo robots. The 'tuned' profile,
# `--settings tuned`:
#   alpha_pi 0.2, lambda_v 0.95, lambda_pi 0.95
# learned faster on the simulated robots (docs/tuning.md, a departure from the paper); try it
# when learning is too slow, by setting those parameters.
learner:
  ros__parameters:
    # joint names (1 to 32); order of the command array
    joints: [joint1, joint2]
    # target positions per joint: one integer for all joints or one per joint, each >= 2 (sec. 5: 8)
    positions: 8
    # angle of position 0 per joint (rad); command limit
    joint_low: [-0.5, -0.5]
    # angle of the last position per joint (rad); command limit
    joint_high: [0.5, 0.5]
    # 'lockstep': one step per new observation; 'realtime': one step per control_period
    mode: lockstep
    # control period in s (sec. 5: about 0.2 s)
    control_period: 0.2
    # 'btac' (binary-tree actor), 'flat' (Boltzmann over joint actions, eq. 10) or 'flat-factored' (one per joint)
    algorithm: btac
    # 'alternating' (sec. 5: joint 1, 2, ..., N, 1, ...), 'sequential' or 'factored' (one tree per joint, sec. 6)
    tree_layout: alternating
    # state features: 'tiles' (Fig. 6 grids 1..7 over all joints), 'hashed' or 'pairs'; 'auto' = tiles for up to 2 joints, else pairs
    state_coding: auto
    # state input: 'commanded' position (sec. 5) or 'measured' joint angles
    state: commanded
    # discount rate (sec. 5: gamma = 0.9, no goal state) [live]
    gamma: 0.9
    # critic learning rate (sec. 5: alpha_v = 0.1) [live]
    alpha_v: 0.1
    # actor learning rate (sec. 5: alpha_pi = 0.1, "somewhat large for practical use") [live]
    alpha_pi: 0.1
    # critic trace decay (sec. 5: lambda_v = 0.9) [live]
    lambda_v: 0.9
    # actor trace decay (sec. 5: lambda_pi = 0.9) [live]
    lambda_pi: 0.9
    # encoder pulses per wheel revolution (sec. 5: 200)
    pulses_per_rev: 200
    # measuring wheel diameter in m (sec. 5: 3 cm)
    wheel_diameter: 0.03
    # counter width of wheel_encoder for wrap-around: 16, 32 or 64
    encoder_bits: 32
    # reward clip, lowest (sec. 5: -128)
    reward_min: -128
    # reward clip, highest (sec. 5: 127)
    reward_max: 127
    # a larger encoder change in one step is impossible: rejected, fresh transition
    max_pulses_per_step: 1000
    # reward from 'wheel_encoder' pulses (sec. 5), 'odometry' (nav_msgs/Odometry) or 'pose' (geometry_msgs/PoseStamped)
    progress_source: wheel_encoder
    # odometry or pose topic ('' = 'odom' for odometry, 'pose' for pose)
    progress_topic: ''
    # odometry/pose: progress along 'x' or 'y' of the frame, 'heading' (the heading at the run's first pose) or 'body' (the robot's heading in the step, as a wheel)
    progress_axis: x
    # odometry/pose: metres per reward unit (the wheel's pulse, so rewards keep its scale)
    progress_unit: 0.00047123889803846896
    # odometry/pose: a larger move in one step (m) is impossible: rejected, fresh transition
    progress_max_jump: 0.1
    # odometry/pose: a jump at least this long (m) is the robot carried back into view: counted as a reposition, not as bad input
    progress_reposition: 0.25
    # seed of the policy sampling
    seed: 0
    # checkpoint file (.npz); '' = no checkpoints
    checkpoint_path: ''
    # steps between checkpoints (0 = only on shutdown) [live]
    checkpoint_interval: 500
    # a pretrained checkpoint (btac pretrain): temperature T0 >= 1 of its policy at load (1 = as learned; higher explores more)
    pretrained_exploration: 3.0
    # learning steps over which the temperature falls from T0 to 1 (a half cosine; 0 = T0 for good)
    pretrained_exploration_steps: 2000
    # a pretrained checkpoint: the policy is worse than chance when the distance over these first steps is below that of learners from scratch (btac pretrain measures it; 0 = no check)
    transfer_check_steps: 200
    # worse than chance: 'warn' (log, /diagnostics) or 'reset' (also restart the actor from zero)
    on_bad_transfer: reset
    # wall-clock s without joint_states or encoder -> STALE [live]
    stale_timeout: 1.0
    # lockstep: wall-clock s before the last command is re-sent [live]
    resend_timeout: 0.25
    # largest change of a command per step in rad (0 = off) [live]
    max_step_change: 0.0
    # measured angle further outside the limits (rad) is bad [live]
    angle_tolerance: 0.2
    # largest estimated actor memory (weights and traces) in MB; a larger layout is refused
    max_actor_mb: 1024.0
    # stop after this many steps (0 = run until shut down)
    max_steps: 0
    # steps start once the command topic has this many subscriptions (the driver; more with a recorder or probe listening), so no first command is lost; 0 = do not wait
    command_subscribers: 1
    # sensor_msgs/Joy of a gamepad (btac_ros gamepad or joy_node): e-stop, pause, carry back, intervene (docs/hands_on.md); '' = none
    joy_topic: joy
    # YAML file of the joy buttons and axes (docs/hands_on.md); '' = the xpad defaults
    joy_mapping: ''
    # the e-stop button is held to run: released, or joy silent for joy_timeout, is stopped
    joy_deadman: false
    # joy_deadman: s without a joy message that stop the robot
    joy_timeout: 0.5
    # per-step log step,reward,distance_cm; '' = none
    steps_csv: ''
    # JSON summary (steps, latency, counters) at exit; '' = none
    summary_path: ''
