# Robot B (paper sec. 5, Fig. 13): two boxes joined by a bend joint and a twist joint.
# joint1 = bend (positive = middle up), joint2 = twist (3 and 4 = untwisted).
# Gait: (2, 3) flat -> (7, 3) bend up while the nose pad grips (pulls the rear box forward)
# -> (7, 7) twist onto a skid -> (2, 7) straighten (pushes the front box forward) -> then the
# same with the opposite twist: (2, 4) (7, 4) (7, 0) (2, 0). Alternating the twist direction
# cancels the yaw each half of the cycle adds.
name: b
title: two boxes joined by a bend joint and a twist joint
urdf: robot_b.urdf
joints: [joint1, joint2]
joint_low: [-0.2, -0.5]
joint_high: [0.8, 0.5]
positions: 8
max_speed: 2.5
max_torque: 0.3
physics_hz: 240
tree_layout: alternating
gait: [[2, 3], [7, 3], [7, 7], [2, 7], [2, 4], [7, 4], [7, 0], [2, 0]]
