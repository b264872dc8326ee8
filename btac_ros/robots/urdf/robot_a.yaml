# Robot A (paper sec. 5, Fig. 13): a box body with a two-link arm.
# joint1 = shoulder (positive = tip down), joint2 = elbow (positive = tip back).
# Gait: (0, 0) tip up and forward -> (5, 0) press it down -> (5, 7) pull it back (drags the
# body forward) -> (0, 7) lift it -> repeat.
name: a
title: box body with a two-link arm (shoulder, elbow)
urdf: robot_a.urdf
joints: [joint1, joint2]
joint_low: [-0.5, -0.5]
joint_high: [0.5, 0.5]
positions: 8
max_speed: 2.5
max_torque: 0.3
physics_hz: 240
tree_layout: alternating
gait: [[0, 0], [5, 0], [5, 7], [0, 7]]
