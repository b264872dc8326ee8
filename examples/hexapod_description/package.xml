<?xml version="1.0"?>
<package format="3">
  <name>hexapod_description</name>
  <version>0.1.0</version>
  <description>An example robot for btac_ros: a printed hexapod with 12 hobby servos.</description>
  <maintainer email="btac_ros@example.com">btac_ros</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>xacro</exec_depend>
  <export><build_type>ament_cmake</build_type></export>
</package>
