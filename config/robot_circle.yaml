# A generic diff-drive robot (plant: diff_drive, as ros2_control's diff_drive_controller
# drives one: TwistStamped cmd_vel with a 0.5 s timeout against its stamp, 50 Hz odometry,
# |v| <= 0.5 m/s, |w| <= 4 rad/s, a 50 ms first-order lag) with 2 mm / 0.005 rad odometry
# noise, following a circle of radius 1 m at 0.2 m/s (period 31.4 s) in odom with an
# obstacle on it at p_d(7.85 s) (A1 violated: deadlock-free freezing moves the held
# point); the controller as robot.launch.py starts it (config/robot.yaml). 34 s: before
# the reference comes back to the obstacle (39.3 s).
#   vfo_avoid simulate config/robot_circle.yaml --out runs/robot_circle
# [chosen]: as robot_line_obstacle.yaml; the robot starts 0.3 m inside the circle,
# facing along it.
experiment:
  ros__parameters:
    duration: 34.0
    description: 'Diff-drive robot: circle at 0.2 m/s past an obstacle, 2 mm noise'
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
    initial_pose: [0.7, 0.0, 1.5707963267948966]
    frame_id: odom
    child_frame_id: base_link
/**/scenario:
  ros__parameters:
    trajectory: circle
    center: [0.0, 0.0]
    amplitude: [1.0, 0.0]
    frequency: [0.2, 0.0]
    obstacles: [0.0, 1.0, 0.1, 0.3]
    frame_id: odom
