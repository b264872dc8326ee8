# Robot C (not in the paper): a four-legged crawler with 8 servos, a hip (fore and aft) and a
# knee (foot up and down) per leg: the paper's task with an 8-d action space (sec. 6).
# Joints (hip, knee) of the legs front-left, front-right, rear-left, rear-right; hip + = foot
# forward, knee + = foot up (knee 0..3 press the foot down, 4..7 lift it).
# Gait, a trot: each step one diagonal pair presses down and swings back (hip 1, knee 1) while
# the other lifts and swings forward (hip 6, knee 4); the pairs swap every step.
# Physics at 120 Hz (half the cost per step of 240 Hz) with contact ERP 0.5, which keeps the
# pressed feet within 2.5 mm of the floor surface at that rate. The factored tree learns the
# gait here and the alternating one does not (docs/robots.md).
name: c
title: 'quadruped crawler: a hip (fore and aft) and a knee (foot up) per leg'
urdf: robot_c.urdf
joints: [fl_hip, fl_knee, fr_hip, fr_knee, rl_hip, rl_knee, rr_hip, rr_knee]
joint_low: [-0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5]
joint_high: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
positions: 8
max_speed: 2.5
max_torque: 0.3
physics_hz: 120
contact_erp: 0.5
tree_layout: factored
gait: [[1, 1, 6, 4, 6, 4, 1, 1], [6, 4, 1, 1, 1, 1, 6, 4]]
