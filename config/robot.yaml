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
    # beyond the paper, on because they measured better on a diff-drive robot with
    # odometry noise (docs/robot.md; benchmarks/results/robot_options.json):
    saddle_preempt: true      # a head-on approach is turned aside before the rim's saddle
    rest_hold: true           # a robot at rest stays at rest: exact zeros within the
    goal_tolerance_xy: 0.005  #   goal tolerance [m] and [rad] while the reference rests,
    goal_tolerance_yaw: 0.05  #   released beyond goal_release x the tolerance
    goal_release: 4.0
    goal_settle_time: 0.2
    bounded_e_a: true         # never unwind turns that noise wound into theta_a
    pose_filter: true         # the law on a Kalman estimate of the odometry pose
    pose_filter_delay: 0.05   #   command to motion: the drive's 50 ms lag [s]
    # progress monitoring (Nav2's progress checker: 0.5 m in 10 s): the 'progress' status
    # on /diagnostics goes WARN, then ERROR with the reason; stop_when_stuck: true sends
    # zeros then, until a new Path
    progress_monitor: true
    progress_distance: 0.5
    progress_timeout: 10.0
    stop_when_stuck: false
