# Learner parameters for a real robot through its driver (servo_driver, ros2_control):
# one step per control_period of the wall clock. Lockstep is for the btac_ros
# simulator only. Load it after the robot's own file:
#   learner --ros-args --params-file config/robot_a.yaml --params-file config/real_robot.yaml
learner:
  ros__parameters:
    # 'lockstep': one step per new observation; 'realtime': one step per control_period
    mode: realtime
