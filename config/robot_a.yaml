# Learner parameters for simulated Robot A (box body with a two-link arm (shoulder, elbow)): `--params-file config/robot_a.yaml`.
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
    # 'alternating' (sec. 5: joint 1, 2, ..., N, 1, ...), 'sequential' or 'factored' (one tree per joint, sec. 6)
    tree_layout: alternating
