<?xml version="1.0"?>
<!-- An example robot for btac_ros (docs/your_robot.md): a printed hexapod with 12 hobby servos.
     Frame: x forward, y left, z up (REP-103); metres, kilograms, radians.
     A hexagonal plate body (22 x 12 x 3 cm, meshes/body.obj; a box of that size collides)
     rests on four low-friction ball skids. Each of the six legs (front, middle, rear on each side) has a hip servo that swings
     it fore and aft about the vertical axis (positive = foot forward) and a knee servo that
     turns it about the fore-aft axis (positive = foot up); it ends in a rubber ball foot that
     just touches the floor at knee 0 while the body rests on its skids. The printed brackets
     and leg bars are one unit-box mesh (meshes/unit_box.stl), scaled.
     Two joints are not servos: the battery is fixed on top, and a passive antenna turns freely
     about the vertical (continuous). -->
<robot name="hexapod" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="mesh" value="package://hexapod_description/meshes"/>
  <xacro:property name="hip_y" value="0.06"/>
  <xacro:property name="limit" value="0.6"/>
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="body">
    <contact><lateral_friction value="0.15"/></contact>
    <inertial><mass value="0.35"/>
      <inertia ixx="4.4625e-4" iyy="1.4379e-3" izz="1.8317e-3" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="${mesh}/body.obj"/></geometry><material name="grey"/></visual>
    <!-- A box for the plate's collisions: a third of the mesh hull's cost per step. -->
    <collision><geometry><box size="0.22 0.12 0.03"/></geometry></collision>
    <xacro:macro name="skid" params="x y">
      <collision><origin xyz="${x} ${y} -0.019"/><geometry><sphere radius="0.004"/></geometry></collision>
    </xacro:macro>
    <xacro:skid x="0.06" y="0.035"/>
    <xacro:skid x="0.06" y="-0.035"/>
    <xacro:skid x="-0.06" y="0.035"/>
    <xacro:skid x="-0.06" y="-0.035"/>
  </link>

  <!-- One leg: side 1 = left, -1 = right; x = the hip's place along the body. -->
  <xacro:macro name="leg" params="prefix x side">
    <link name="${prefix}_coxa">
      <inertial><origin xyz="0 ${side * 0.01} 0"/><mass value="0.015"/>
        <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
      <visual><origin xyz="0 ${side * 0.01} 0"/>
        <geometry><mesh filename="${mesh}/unit_box.stl" scale="0.016 0.02 0.014"/></geometry>
        <material name="orange"/></visual>
    </link>
    <link name="${prefix}_leg">
      <contact><lateral_friction value="1"/></contact>
      <inertial><origin xyz="0 ${side * 0.0225} -0.0075"/><mass value="0.015"/>
        <inertia ixx="2.9125e-06" iyy="2.9125e-06" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
      <visual><origin xyz="0 ${side * 0.0225} -0.0075" rpy="${-side * 0.321751} 0 0"/>
        <geometry><mesh filename="${mesh}/unit_box.stl" scale="0.008 0.0474342 0.006"/></geometry>
        <material name="orange"/></visual>
      <visual><origin xyz="0 ${side * 0.045} -0.015"/><geometry><sphere radius="0.008"/></geometry>
        <material name="black"/></visual>
      <collision><origin xyz="0 ${side * 0.045} -0.015"/><geometry><sphere radius="0.008"/></geometry></collision>
    </link>
    <!-- hip: yaw of the leg; positive = foot forward. -->
    <joint name="${prefix}_hip" type="revolute">
      <parent link="body"/><child link="${prefix}_coxa"/>
      <origin xyz="${x} ${side * hip_y} 0"/><axis xyz="0 0 ${-side}"/>
      <limit lower="${-limit}" upper="${limit}" effort="1.5" velocity="5.8"/>
    </joint>
    <!-- knee: about the fore-aft axis; positive = foot up. -->
    <joint name="${prefix}_knee" type="revolute">
      <parent link="${prefix}_coxa"/><child link="${prefix}_leg"/>
      <origin xyz="0 ${side * 0.02} 0"/><axis xyz="${side} 0 0"/>
      <limit lower="${-limit}" upper="${limit}" effort="1.5" velocity="5.8"/>
    </joint>
  </xacro:macro>

  <xacro:leg prefix="lf" x="0.085" side="1"/>
  <xacro:leg prefix="lm" x="0" side="1"/>
  <xacro:leg prefix="lr" x="-0.085" side="1"/>
  <xacro:leg prefix="rf" x="0.085" side="-1"/>
  <xacro:leg prefix="rm" x="0" side="-1"/>
  <xacro:leg prefix="rr" x="-0.085" side="-1"/>

  <link name="battery">
    <inertial><mass value="0.1"/>
      <inertia ixx="2.1e-5" iyy="5.4e-5" izz="6.7e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="0.08 0.05 0.02"/></geometry><material name="black"/></visual>
    <collision><geometry><box size="0.08 0.05 0.02"/></geometry></collision>
  </link>
  <joint name="battery_mount" type="fixed">
    <parent link="body"/><child link="battery"/><origin xyz="0.02 0 0.025"/>
  </joint>
  <link name="antenna">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.003"/>
      <inertia ixx="4e-7" iyy="4e-7" izz="1e-8" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.02"/><geometry><cylinder radius="0.002" length="0.04"/></geometry>
      <material name="black"/></visual>
  </link>
  <joint name="antenna_swivel" type="continuous">
    <parent link="body"/><child link="antenna"/><origin xyz="-0.08 0 0.015"/><axis xyz="0 0 1"/>
  </joint>
</robot>
