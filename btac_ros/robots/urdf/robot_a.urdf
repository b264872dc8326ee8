<?xml version="1.0"?>
<!-- Robot A (paper Fig. 13): a box body with a two-link arm at the front.
     Frame: x forward, y left, z up (REP-103); metres, kilograms, radians.
     The shoulder sits low at the front of the body. At the joints' zero angles the upper arm
     points 43 deg up and the forearm straight down, its rubber tip just on the floor, so the
     shoulder (joint1) mostly presses the tip down or lifts it and the elbow (joint2) mostly
     swings it fore and aft. The body slides on two low-friction skids; pressing the tip down,
     swinging it back, lifting it and swinging it forward drags the body forward. -->
<robot name="robot_a">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="body">
    <contact><lateral_friction value="0.15"/></contact>
    <inertial>
      <mass value="0.40"/>
      <inertia ixx="3.9e-4" iyy="9.1e-4" izz="1.2e-3" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><box size="0.16 0.10 0.04"/></geometry><material name="grey"/></visual>
    <!-- Skids (friction 0.15): the body's only collision shapes. The box itself never reaches
         the floor (checked over gait and random runs), so it has no collision shape. -->
    <collision><origin xyz="-0.07 0 -0.023"/><geometry><box size="0.02 0.09 0.006"/></geometry></collision>
    <collision><origin xyz="0.06 0 -0.023"/><geometry><box size="0.02 0.09 0.006"/></geometry></collision>
  </link>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.04 0 0"/>
      <mass value="0.04"/>
      <inertia ixx="2e-6" iyy="2.2e-5" izz="2.2e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0.04 0 0"/><geometry><box size="0.08 0.02 0.01"/></geometry><material name="blue"/></visual>
  </link>

  <link name="forearm">
    <contact><lateral_friction value="1.0"/></contact>
    <inertial>
      <origin xyz="0.04 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="1e-6" iyy="1.6e-5" izz="1.6e-5" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0.04 0 0"/><geometry><box size="0.08 0.016 0.008"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0.08 0 0"/><geometry><sphere radius="0.01"/></geometry><material name="black"/></visual>
    <!-- Rubber tip (friction 1.0): the forearm's only collision shape. -->
    <collision><origin xyz="0.08 0 0"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>

  <!-- Shoulder: pitch about +y at the front bottom edge of the body; positive = arm down
       (the right-hand rule about +y turns +x towards -z). -->
  <joint name="joint1" type="revolute">
    <parent link="body"/><child link="upper_arm"/>
    <origin xyz="0.085 0 -0.01" rpy="0 -0.75 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="1.0" velocity="10.0"/>
  </joint>
  <!-- Elbow: pitch about +y at the end of the upper arm; positive = tip swings back. -->
  <joint name="joint2" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.08 0 0" rpy="0 2.32 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="1.0" velocity="10.0"/>
  </joint>
</robot>
