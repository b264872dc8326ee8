# Learner node defaults (sec. 5 of the paper); `learner --help` lists the same.
learner:
  ros__parameters:
    # joint names; order of the command array
    joints: [joint1, joint2]
    # target positions per joint (paper: 8, indices 0..7)
    positions: 8
    # angle of position 0 per joint (rad); command limit
    joint_low: [-0.5, -0.5]
    # angle of the last position per joint (rad); limit
    joint_high: [0.5, 0.5]
    # 'lockstep': one step per new observation; 'realtime': timer at control_period
    mode: lockstep
    # control period in s (realtime mode timer, ROS time)
    control_period: 0.2
    # 'btac' (binary-tree actor) or 'flat' (Boltzmann, eq. 10)
    algorithm: btac
    # 'alternating' (sec. 5: joint 1, joint 2, ...), 'sequential' or 'factored'
    tree_layout: alternating
    # state input: 'commanded' position (paper sec. 5) or 'measured' joint angles
    state: commanded
    # discount rate (sec. 5: 0.9)
    gamma: 0.9
    # critic learning rate (sec. 5: 0.1)
    alpha_v: 0.1
    # actor learning rate (sec. 5: 0.1)
    alpha_pi: 0.1
    # critic trace decay (sec. 5: 0.9)
    lambda_v: 0.9
    # actor trace decay (sec. 5: 0.9)
    lambda_pi: 0.9
    # encoder pulses per wheel revolution (sec. 5: 200)
    pulses_per_rev: 200
    # measuring wheel diameter in m (sec. 5: 0.03)
    wheel_diameter: 0.03
    # counter width of wheel_encoder for wrap-around: 16, 32 or 64
    encoder_bits: 32
    # reward clip, lowest (sec. 5: -128)
    reward_min: -128
    # reward clip, highest (sec. 5: 127)
    reward_max: 127
    # a larger encoder change in one step is impossible: rejected, fresh transition
    max_pulses_per_step: 1000
    # seed of the policy sampling
    seed: 0
    # checkpoint file (.npz); '' = no checkpoints
    checkpoint_path: ''
    # steps between checkpoints (0 = only on shutdown)
    checkpoint_interval: 500
    # wall-clock s without joint_states or encoder -> STALE
    stale_timeout: 1.0
    # lockstep: wall-clock s before the last command is re-sent
    resend_timeout: 0.25
    # largest change of a command per step in rad (0 = off)
    max_step_change: 0.0
    # measured angle further outside the limits (rad) is bad
    angle_tolerance: 0.2
    # stop after this many steps (0 = run until shut down)
    max_steps: 0
    # per-step log step,reward,distance_cm; '' = none
    steps_csv: ''
    # JSON summary (steps, latency, counters) at exit; '' = none
    summary_path: ''
