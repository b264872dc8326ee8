<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>btac_ros</name>
  <version>0.1.0</version>
  <description>
    Robot-in-the-loop reinforcement learning with the binary-tree actor-critic (BTAC):
    a learner node, a PyBullet simulator node for hobby-servo crawling robots, and a
    ROS-free numpy core that reproduces the paper's puddle-world experiment.
  </description>
  <maintainer email="btac-ros@example.com">btac_ros developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- Every runtime import; which rosdep keys were checked: docs/packaging.md. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>xacro</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-evdev</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-smbus2</exec_depend>
  <exec_depend>python3-gpiozero</exec_depend>
  <!-- Not in rosdep's base keys as far as we know: installed from PyPI by setup.py (pip). -->
  <exec_depend>python3-gymnasium-pip</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <!-- test/test_lint.py runs ruff (from pip, setup.py [test]) with ament_flake8/pep257's rules. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
