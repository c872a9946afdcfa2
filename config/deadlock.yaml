# Beyond the paper: a scene that violates A1. The Lissajous of experiment 1 passes right
# through the zone D of an obstacle placed on it (at p_d(8 s)); with the paper's freezing
# the reference is held at a point inside D and the robot rests for ever in Gamma. With
# advance_out_of_d (the default) the held point moves forward to the first trajectory
# point 5 cm outside D and the robot goes round and carries on. Compare:
#   vfo_avoid simulate config/deadlock.yaml --out runs/deadlock
#   (and the same with vfo_controller advance_out_of_d: false)
# The robot starts on the reference at p_d(0), facing along it. 36 s: the reference comes
# back to the obstacle after one period (31.4 s).
experiment:
  ros__parameters:
    duration: 36.0
    description: 'A1 violated: the reference crosses the obstacle zone (deadlock-free freezing)'
/**/vfo_controller:
  ros__parameters:
    k1: 2.0
    kp: 1.0
    omega_wheel_max: 10.0
    wheel_radius: 0.026
    wheel_base: 0.066
    control_rate: 45.0
    freeze_mode: jump
    advance_out_of_d: true
/**/mtv3_emulator:
  ros__parameters:
    wheel_radius: 0.026
    wheel_base: 0.066
    drive_rate: 512.0
    transport_delay: 0.022
    frame_loss: 0.01
    vision_rate: 45.0
    seed: 1
    initial_pose: [0.0, 0.256, 0.889]
/**/scenario:
  ros__parameters:
    trajectory: lissajous
    center: [0.0, 0.0]
    amplitude: [0.3, 0.8]
    frequency: [0.4, 0.2]
    phase: [0.0, 0.39269908169872414]
    obstacles: [-0.018, 0.73, 0.1, 0.3]
