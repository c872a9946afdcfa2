# The base of the robot campaigns (config/campaigns/robot_options.yaml, robot_montecarlo.yaml):
# the controller as config/robot.yaml configures it (odometry in, TwistStamped out, one step
# per odometry message; TurtleBot3 Burger wheels and limit: 0.22 m/s at the wheels) on a
# generic diff-drive robot as ros2_control's diff_drive_controller drives one (50 Hz
# odometry, TwistStamped with a 0.5 s timeout, a 50 ms first-order lag, TurtleBot3 Burger
# limits |v| <= 0.22 m/s, |w| <= 2.84 rad/s) with 2 mm / 0.005 rad odometry noise. The
# campaigns draw the reference and the obstacles (random_scenes: references up to 0.7 x
# the wheel limit, 0.15 m/s), the start and the noise seed per scene; the scenario here is
# what `vfo_avoid simulate` runs: the straight head-on Path of robot_line_obstacle.yaml at
# 0.1 m/s. The law's options are robot.yaml's (the campaigns switch them per variant);
# robot_radius stays 0 so that the scenes' r and R are those the centre keeps.
#   vfo_avoid simulate config/robot_scenes.yaml --out runs/robot_scenes
experiment:
  ros__parameters:
    duration: 40.0
    description: 'TurtleBot-class diff-drive robot, robot.yaml options: head-on Path, 2 mm noise'
/**/vfo_controller:
  ros__parameters:
    pose_source: odometry
    command_output: twist
    trigger: pose
    wheel_radius: 0.033
    wheel_base: 0.160
    omega_wheel_max: 6.6
    pose_rate: 50.0
    control_rate: 50.0
    frame_id: odom
    cmd_vel_frame_id: base_link
    saddle_preempt: true
    rest_hold: true
    bounded_e_a: true
    pose_filter: true
    pose_filter_delay: 0.05
/**/mtv3_emulator:
  ros__parameters:
    plant: diff_drive
    wheel_radius: 0.033
    wheel_base: 0.160
    drive_rate: 100.0
    v_max: 0.22
    w_max: 2.84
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
