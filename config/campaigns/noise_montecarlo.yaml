# The Monte-Carlo campaign of config/campaigns/montecarlo.yaml (the same 1000 scenes,
# seed 1) under camera noise, 5 mm on x and y and 0.01 rad on theta, with the options
# against it off and on (pose_filter at its defaults with zone_hysteresis 0.01 m).
# Judged on the ground truth: collisions at the drive rate, convergence of the true pose
# (||e|| < 1 cm within 20 s of the last exit from Gamma).
#   vfo_avoid campaign config/campaigns/noise_montecarlo.yaml --out runs/noise_montecarlo
description: Random scenes under 5 mm / 0.01 rad of pose noise, options off and on
seed: 1
scenes: 1000
scene:
  generator: random
  max_obstacles: 10
  duration: 60.0
  start_outside_d: false
set:
  mtv3_emulator.pose_noise_xy: 0.005
  mtv3_emulator.pose_noise_theta: 0.01
variants:
  options_off: {vfo_controller.pose_filter: false}
  options_on: {vfo_controller.pose_filter: true, vfo_controller.zone_hysteresis: 0.01}
