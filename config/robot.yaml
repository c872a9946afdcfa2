# The controller alone on a standard ROS 2 differential-drive robot (launch/robot.launch.py):
# the pose from nav_msgs/Odometry on odom (remapped by odom_topic, e.g. /odom of a
# TurtleBot or diff_drive_controller, or robot_localization's odometry/filtered), the
# command as geometry_msgs/TwistStamped on cmd_vel (remapped by cmd_vel_topic, e.g.
# /diff_drive_controller/cmd_vel). The reference (a nav_msgs/Path: time-stamped, or a
# planner's untimed one, timed here at path_speed) and the obstacles (rows [x, y, r, R],
# r the obstacle's own radius) come from your planner, in the odometry's frame.
/**/vfo_controller:
  ros__parameters:
    pose_source: odometry     # nav_msgs/Odometry on odom
    command_output: twist     # geometry_msgs/TwistStamped on cmd_vel: v = u2, w = u1
    trigger: pose             # one control step per odometry message
    # EXAMPLE values of a TurtleBot-class robot (TurtleBot3 Burger: 33 mm wheel radius,
    # 160 mm between the wheels, 0.22 m/s top speed = 6.67 rad/s at the wheels).
    # Replace them with your robot's: the limit of eq. (39) scales every command below it.
    wheel_radius: 0.033       # [m], example value
    wheel_base: 0.160         # [m], example value
    omega_wheel_max: 6.6      # [rad/s], example value
    pose_rate: 50.0           # odometry rate [Hz], diff_drive_controller publish_rate: 3 periods old stops
    control_rate: 20.0        # watchdog rate [Hz]: zeros while the odometry is stale
    frame_id: odom            # frame of obstacle_markers: the odometry's frame
    cmd_vel_frame_id: base_link
    # the footprint: a circle of this radius around base_link holds the robot (TurtleBot3
    # Burger: 0.105 m); every obstacle's r and R grow by it (docs/footprint.md)
    robot_radius: 0.105       # [m], example value
    # an untimed Path (Nav2 planner, RViz) is timed at these: well below the 0.22 m/s top
    path_timing: auto
    path_speed: 0.1           # [m/s]
    path_accel: 0.2           # [m/s^2]
    path_lateral_accel: 0.2   # [m/s^2]
