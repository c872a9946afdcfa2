# A moving obstacle crossing the path (issue 27): the diff-drive robot of
# config/robot_line_obstacle.yaml (2 mm / 0.005 rad odometry noise, 50 ms lag) follows the
# straight Path at 0.1 m/s; an obstacle (r 0.1 m, R 0.3 m) crosses it from the right at
# 0.1 m/s and is on the path at x = 1.5 m just when p_d passes there (obstacle_motion:
# crossing). The scenario republishes its position and velocity at 10 Hz.
#   vfo_avoid simulate config/robot_crossing.yaml --out runs/robot_crossing
experiment:
  ros__parameters:
    duration: 40.0
    description: 'Diff-drive robot: straight Path at 0.1 m/s, an obstacle crossing it at 0.1 m/s, 2 mm noise'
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
    obstacle_motion: crossing
    obstacle_speed: 0.1
    obstacle_rate: 10.0
    frame_id: odom
