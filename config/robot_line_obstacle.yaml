# A generic diff-drive robot (plant: diff_drive, as ros2_control's diff_drive_controller
# drives one: TwistStamped cmd_vel with a 0.5 s timeout against its stamp, 50 Hz odometry,
# |v| <= 0.5 m/s, |w| <= 4 rad/s, a 50 ms first-order lag) with 2 mm / 0.005 rad odometry
# noise, following a straight time-stamped Path at 0.1 m/s (30 s, 3 m) in odom with an
# obstacle on it at 1.5 m: the head-on approach of issue 23. The controller runs as
# robot.launch.py starts it (config/robot.yaml: odometry in, TwistStamped out, one step per
# odometry message) with a TurtleBot-class wheel geometry:
#   vfo_avoid simulate config/robot_line_obstacle.yaml --out runs/robot_line_obstacle
# [chosen]: omega_wheel_max 15 rad/s (0.495 m/s at the wheel radius, within v_max), the
# update loop at 100 Hz, no command delay or loss; the robot starts on p_d(0).
experiment:
  ros__parameters:
    duration: 40.0
    description: 'Diff-drive robot: straight Path at 0.1 m/s through an obstacle, 2 mm noise'
/**/vfo_controller:
  ros__parameters:
    pose_source: odometry
    command_output: twist
    trigger: pose
    wheel_radius: 0.033
    wheel_base: 0.160
    omega_wheel_max: 15.0
    pose_rate: 50.0
    control_rate: 50.0
    frame_id: odom
    cmd_vel_frame_id: base_link
/**/mtv3_emulator:
  ros__parameters:
    plant: diff_drive
    wheel_radius: 0.033
    wheel_base: 0.160
    drive_rate: 100.0
    v_max: 0.5
    w_max: 4.0
    lag_time_constant: 0.05
    command_timeout: 0.5
    transport_delay: 0.0
    frame_loss: 0.0
    vision_rate: 50.0
    pose_noise_xy: 0.002
    pose_noise_theta: 0.005
    seed: 1
    initial_pose: [0.0, 0.0, 0.0]
    frame_id: odom
    child_frame_id: base_link
/**/scenario:
  ros__parameters:
    trajectory: line
    center: [0.0, 0.0]
    line_heading: 0.0
    line_speed: 0.1
    duration: 30.0
    obstacles: [1.5, 0.0, 0.1, 0.3]
    frame_id: odom
