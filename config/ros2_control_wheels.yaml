# ros2_control: the controller's wheel_velocities straight to the wheel joints, for a robot
# whose pose comes from elsewhere (motion capture on pose, robot_localization on odom).
#
# wheel_velocities is std_msgs/Float64MultiArray [omega_R, omega_L] in rad/s, the
# ~/commands of velocity_controllers/JointGroupVelocityController, whose values follow the
# order of its joints parameter: the RIGHT wheel first. Load this file into the
# controller_manager (with your robot's hardware description), give vfo_controller
# command_output: wheels, and remap its topic, e.g.
#
#   ros2 launch vfo_avoid_ros robot.launch.py params_file:=<your file with
#       command_output: wheels> wheel_velocities_topic:=/wheel_velocity_controller/commands
#   (with ros2 run: --ros-args -r wheel_velocities:=/wheel_velocity_controller/commands)
#
# JointGroupVelocityController has no command timeout (ros2_controllers#95): the wheels
# keep the last command until the next one. vfo_controller sends exact zeros when the pose
# is stale and on Ctrl-C; a killed controller leaves the wheels turning.
controller_manager:
  ros__parameters:
    update_rate: 100  # [Hz]
    wheel_velocity_controller:
      type: velocity_controllers/JointGroupVelocityController

wheel_velocity_controller:
  ros__parameters:
    joints:               # order matters: [omega_R, omega_L]
      - right_wheel_joint
      - left_wheel_joint
