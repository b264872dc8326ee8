# An example robot file (docs/your_robot.md): the printed hexapod of hexapod_description,
# written as xacro with its meshes behind package:// URIs (found through package.xml).
# Joints: (hip, knee) of the legs left front, middle, rear, then right front, middle, rear;
# hip + = foot forward, knee + = foot up (knee 0..3 press the foot down, 4..7 lift it).
# Gait, a tripod: each step one tripod (left front, right middle, left rear) presses down and
# swings back (hip 1, knee 1) while the other lifts and swings forward (hip 6, knee 4).
name: hexapod
title: 'printed hexapod: a hip (fore and aft) and a knee (foot up) per leg, 12 servos'
urdf: hexapod_description/urdf/hexapod.urdf.xacro
joints: [lf_hip, lf_knee, lm_hip, lm_knee, lr_hip, lr_knee,
         rf_hip, rf_knee, rm_hip, rm_knee, rr_hip, rr_knee]
joint_low: [-0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5]
joint_high: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5]
positions: 8
max_speed: 2.5
max_torque: 0.3
physics_hz: 120
contact_erp: 0.5
tree_layout: factored
gait: [[1, 1, 6, 4, 1, 1, 6, 4, 1, 1, 6, 4],
       [6, 4, 1, 1, 6, 4, 1, 1, 6, 4, 1, 1]]
