<?xml version="1.0"?>
<!-- Robot C: a four-legged crawler with 8 hobby servos, in the style of hobby quadrupeds.
     Frame: x forward, y left, z up (REP-103); metres, kilograms, radians.
     A 15 x 10 x 3 cm box body rests on four low-friction ball skids (friction 0.15). At each
     corner a hip servo turns a short bracket (coxa) about the vertical axis, so the leg swings
     fore and aft (positive = foot forward), and a knee servo at the bracket's end turns the
     leg about the fore-aft axis (positive = foot up). Each leg ends in a rubber ball foot
     (friction 1.0), 6.5 cm out from the hip axis. At knee angle 0 the foot just touches the
     floor while the body rests on its skids: a knee below 0 presses the foot down and takes
     weight off the skids, a knee above 0 lifts it clear. A foot pressed down while its hip
     swings back pushes the body forward; lifted feet swing forward freely.
     Only the skids and the feet collide (one contact point each): the box, brackets and leg
     bars never reach the floor (checked over gait and random runs). -->
<robot name="robot_c">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="body">
    <contact><lateral_friction value="0.15"/></contact>
    <inertial><mass value="0.25"/>
      <inertia ixx="0.000227083" iyy="0.0004875" izz="0.000677083" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="0.15 0.1 0.03"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.06 0.035 -0.019"/><geometry><sphere radius="0.004"/></geometry></collision>
    <collision><origin xyz="0.06 -0.035 -0.019"/><geometry><sphere radius="0.004"/></geometry></collision>
    <collision><origin xyz="-0.06 0.035 -0.019"/><geometry><sphere radius="0.004"/></geometry></collision>
    <collision><origin xyz="-0.06 -0.035 -0.019"/><geometry><sphere radius="0.004"/></geometry></collision>
  </link>

  <link name="fl_coxa">
    <inertial><origin xyz="0 0.01 0"/><mass value="0.015"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.01 0"/><geometry><box size="0.016 0.02 0.014"/></geometry><material name="blue"/></visual>
  </link>
  <link name="fl_leg">
    <contact><lateral_friction value="1"/></contact>
    <inertial><origin xyz="0 0.0225 -0.0075"/><mass value="0.015"/>
      <inertia ixx="2.9125e-06" iyy="2.9125e-06" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.0225 -0.0075" rpy="-0.321751 0 0"/><geometry><box size="0.008 0.0474342 0.006"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <!-- fl hip: yaw of the leg; positive = foot forward. -->
  <joint name="fl_hip" type="revolute">
    <parent link="body"/><child link="fl_coxa"/>
    <origin xyz="0.055 0.05 0"/><axis xyz="0 0 -1"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>
  <!-- fl knee: about the fore-aft axis; positive = foot up. -->
  <joint name="fl_knee" type="revolute">
    <parent link="fl_coxa"/><child link="fl_leg"/>
    <origin xyz="0 0.02 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>

  <link name="fr_coxa">
    <inertial><origin xyz="0 -0.01 0"/><mass value="0.015"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.01 0"/><geometry><box size="0.016 0.02 0.014"/></geometry><material name="blue"/></visual>
  </link>
  <link name="fr_leg">
    <contact><lateral_friction value="1"/></contact>
    <inertial><origin xyz="0 -0.0225 -0.0075"/><mass value="0.015"/>
      <inertia ixx="2.9125e-06" iyy="2.9125e-06" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.0225 -0.0075" rpy="0.321751 0 0"/><geometry><box size="0.008 0.0474342 0.006"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 -0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 -0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <!-- fr hip: yaw of the leg; positive = foot forward. -->
  <joint name="fr_hip" type="revolute">
    <parent link="body"/><child link="fr_coxa"/>
    <origin xyz="0.055 -0.05 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>
  <!-- fr knee: about the fore-aft axis; positive = foot up. -->
  <joint name="fr_knee" type="revolute">
    <parent link="fr_coxa"/><child link="fr_leg"/>
    <origin xyz="0 -0.02 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>

  <link name="rl_coxa">
    <inertial><origin xyz="0 0.01 0"/><mass value="0.015"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.01 0"/><geometry><box size="0.016 0.02 0.014"/></geometry><material name="blue"/></visual>
  </link>
  <link name="rl_leg">
    <contact><lateral_friction value="1"/></contact>
    <inertial><origin xyz="0 0.0225 -0.0075"/><mass value="0.015"/>
      <inertia ixx="2.9125e-06" iyy="2.9125e-06" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0.0225 -0.0075" rpy="-0.321751 0 0"/><geometry><box size="0.008 0.0474342 0.006"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <!-- rl hip: yaw of the leg; positive = foot forward. -->
  <joint name="rl_hip" type="revolute">
    <parent link="body"/><child link="rl_coxa"/>
    <origin xyz="-0.055 0.05 0"/><axis xyz="0 0 -1"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>
  <!-- rl knee: about the fore-aft axis; positive = foot up. -->
  <joint name="rl_knee" type="revolute">
    <parent link="rl_coxa"/><child link="rl_leg"/>
    <origin xyz="0 0.02 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>

  <link name="rr_coxa">
    <inertial><origin xyz="0 -0.01 0"/><mass value="0.015"/>
      <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.01 0"/><geometry><box size="0.016 0.02 0.014"/></geometry><material name="blue"/></visual>
  </link>
  <link name="rr_leg">
    <contact><lateral_friction value="1"/></contact>
    <inertial><origin xyz="0 -0.0225 -0.0075"/><mass value="0.015"/>
      <inertia ixx="2.9125e-06" iyy="2.9125e-06" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 -0.0225 -0.0075" rpy="0.321751 0 0"/><geometry><box size="0.008 0.0474342 0.006"/></geometry><material name="blue"/></visual>
    <visual><origin xyz="0 -0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 -0.045 -0.015"/><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <!-- rr hip: yaw of the leg; positive = foot forward. -->
  <joint name="rr_hip" type="revolute">
    <parent link="body"/><child link="rr_coxa"/>
    <origin xyz="-0.055 -0.05 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>
  <!-- rr knee: about the fore-aft axis; positive = foot up. -->
  <joint name="rr_knee" type="revolute">
    <parent link="rr_coxa"/><child link="rr_leg"/>
    <origin xyz="0 -0.02 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="1.0" velocity="10.0"/>
  </joint>
</robot>
