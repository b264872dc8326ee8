<?xml version="1.0"?>
<!-- Robot B (paper Fig. 13): two boxes joined by an actuated joint pair that bends and
     twists the body. Frame: x forward, y left, z up (REP-103); metres, kilograms, radians.
     The rear box stands on four ball feet (friction 0.4). The front box stands on a rubber pad at
     its nose (friction 1.0) and two side skids (friction 0.1) 2 mm higher. Untwisted, the
     nose pad grips; twisted either way, the front box rolls onto a skid and slides. Bending
     up while untwisted pulls the rear box forward; straightening while twisted pushes the
     front box forward: an inchworm gait. -->
<robot name="robot_b">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="white"><color rgba="0.9 0.9 0.9 1"/></material>

  <link name="rear_box">
    <contact><lateral_friction value="0.4"/></contact>
    <inertial>
      <mass value="0.25"/>
      <inertia ixx="1.9e-4" iyy="2.3e-4" izz="3.9e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><box size="0.10 0.09 0.03"/></geometry><material name="grey"/></visual>
    <!-- Only the parts that touch the floor collide (the boxes never reach it: checked over
         gait and random runs). Four ball feet r = 4 mm, 4 mm below the box: one contact
         point each, where a flat pad gives up to four. -->
    <collision><origin xyz="-0.04 0.035 -0.015"/><geometry><sphere radius="0.004"/></geometry></collision>
    <collision><origin xyz="-0.04 -0.035 -0.015"/><geometry><sphere radius="0.004"/></geometry></collision>
    <collision><origin xyz="0.04 0.035 -0.015"/><geometry><sphere radius="0.004"/></geometry></collision>
    <collision><origin xyz="0.04 -0.035 -0.015"/><geometry><sphere radius="0.004"/></geometry></collision>
  </link>

  <link name="hinge">
    <inertial>
      <mass value="0.02"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin rpy="1.5708 0 0"/><geometry><cylinder radius="0.006" length="0.05"/></geometry><material name="black"/></visual>
  </link>

  <link name="front_box">
    <contact><lateral_friction value="0.1"/></contact>
    <inertial>
      <origin xyz="0.055 0 0"/>
      <mass value="0.12"/>
      <inertia ixx="6e-5" iyy="1.1e-4" izz="1.6e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0.055 0 0"/><geometry><box size="0.10 0.07 0.03"/></geometry><material name="blue"/></visual>
    <!-- Side skids (friction 0.1). -->
    <collision><origin xyz="0.055 0.03 -0.017"/><geometry><box size="0.09 0.01 0.004"/></geometry></collision>
    <collision><origin xyz="0.055 -0.03 -0.017"/><geometry><box size="0.09 0.01 0.004"/></geometry></collision>
    <visual><origin xyz="0.055 0.03 -0.017"/><geometry><box size="0.09 0.01 0.004"/></geometry><material name="white"/></visual>
    <visual><origin xyz="0.055 -0.03 -0.017"/><geometry><box size="0.09 0.01 0.004"/></geometry><material name="white"/></visual>
  </link>

  <!-- Nose pad: grips (friction 1.0). A separate link because PyBullet's friction is per link. -->
  <link name="nose_pad">
    <contact><lateral_friction value="1.0"/></contact>
    <inertial>
      <mass value="0.005"/>
      <inertia ixx="2e-7" iyy="2e-7" izz="3e-7" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><box size="0.015 0.02 0.008"/></geometry><material name="black"/></visual>
    <collision><geometry><box size="0.015 0.02 0.008"/></geometry></collision>
  </link>

  <!-- Bend: pitch about +y between the boxes; positive = middle up (inchworm). -->
  <joint name="joint1" type="revolute">
    <parent link="rear_box"/><child link="hinge"/>
    <origin xyz="0.055 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.9" effort="1.0" velocity="10.0"/>
  </joint>
  <!-- Twist: roll about +x; positive = front box rolls to its left. -->
  <joint name="joint2" type="revolute">
    <parent link="hinge"/><child link="front_box"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>
  <joint name="nose_pad_mount" type="fixed">
    <parent link="front_box"/><child link="nose_pad"/>
    <origin xyz="0.095 0 -0.017"/>
  </joint>
</robot>
