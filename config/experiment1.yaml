# Experiment 1 of the paper (Sec. 5.2, Figs. 6-10): one obstacle, the reference frozen
# while the robot is in Gamma (A2, mode 'jump'), start near the saddle point (Fig. 4).
# Paper values: k1 = 2, kp = 1, omega_wmax = 10 rad/s, obstacle r = 0.1 m at (0.48, -0.3),
# R = 0.3 m, a Lissajous reference centred at the origin, 45 Hz vision/control, 512 Hz PI
# loops, delay bound 22 ms, 1 % frame loss.
# [chosen] (not in the paper): the Lissajous x = 0.3 sin(0.4 t), y = 0.8 sin(0.2 t + pi/8)
# (a figure eight; top speed 0.19 m/s < 0.26 m/s = omega_wmax r_w; it passes 0.374 m from
# the obstacle centre, so A1 holds with 7 cm to spare), the MTV3 wheel
# radius and track, the motor constants, and the start pose: just outside R on the line
# from p_d(0) through the obstacle centre, facing p_d(0).
experiment:
  ros__parameters:
    duration: 30.0
    description: 'Experiment 1: single obstacle, frozen reference, start near the saddle'
/**/vfo_controller:
  ros__parameters:
    k1: 2.0
    kp: 1.0
    omega_wheel_max: 10.0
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
    seed: 1
    initial_pose: [0.679, -0.551, 2.24]
/**/scenario:
  ros__parameters:
    trajectory: lissajous
    center: [0.0, 0.0]
    amplitude: [0.3, 0.8]
    frequency: [0.4, 0.2]
    phase: [0.0, 0.39269908169872414]
    obstacles: [0.48, -0.3, 0.1, 0.3]
