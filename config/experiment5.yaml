# Experiment 5 of the paper (Sec. 5.6, Figs. 26-30): as experiment 3 with the wheel
# limit raised to omega_wmax = 40 rad/s (the robot moves faster, so the loop delay
# brings it closer to the obstacle).
# Shared with experiment 1 (see config/experiment1.yaml for every value the paper gives
# and every value chosen): k1 = 2, kp = 1, r = 0.1 m obstacle at (0.48, -0.3) with
# R = 0.3 m, the same Lissajous reference and start pose near the saddle point.
# [chosen] the second obstacle (the paper does not give it): r = 0.1 m at (0.5, 0.4) with
# R = 0.3 m; the zones D are 0.70 m apart (A3 holds: > R1 + R2 = 0.6 m), the reference
# keeps outside both (A1), and the robot's transient passes through both Gamma.
experiment:
  ros__parameters:
    duration: 30.0
    description: 'Experiment 5: two obstacles, omega_wmax = 40 rad/s'
/**/vfo_controller:
  ros__parameters:
    k1: 2.0
    kp: 1.0
    omega_wheel_max: 40.0
    wheel_radius: 0.026
    wheel_base: 0.066
    control_rate: 45.0
    freeze_mode: jump
/**/mtv3_emulator:
  ros__parameters:
    wheel_radius: 0.026
    wheel_base: 0.066
    drive_rate: 512.0
    transport_delay: 0.022
    frame_loss: 0.01
    vision_rate: 45.0
    seed: 5
    initial_pose: [0.679, -0.551, 2.24]
/**/scenario:
  ros__parameters:
    trajectory: lissajous
    center: [0.0, 0.0]
    amplitude: [0.3, 0.8]
    frequency: [0.4, 0.2]
    phase: [0.0, 0.39269908169872414]
    obstacles: [0.48, -0.3, 0.1, 0.3, 0.5, 0.4, 0.1, 0.3]
