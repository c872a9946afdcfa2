# Noise rows of the fault sweep (docs/beyond_the_paper.md), options against camera noise off and
# on (pose_filter at its defaults with zone_hysteresis 0.01 m, control/pose_filter.py):
# the same 60 random scenes as config/campaigns/fault_sweep.yaml (seed 2, starts outside
# every D), one noise level at a time, judged on the ground truth.
#   vfo_avoid campaign config/campaigns/noise_sweep.yaml --out runs/noise_sweep
description: Pose noise one level at a time, pose filter and zone hysteresis off and on
seed: 2
scenes: 60
scene:
  generator: random
  max_obstacles: 10
  duration: 50.0
  start_outside_d: true
sweep:
  mode: each
  parameters:
    mtv3_emulator.pose_noise_xy: [0.0, 0.002, 0.005, 0.01, 0.02]
    mtv3_emulator.pose_noise_theta: [0.0, 0.005, 0.01, 0.02, 0.05]
variants:
  options_off: {vfo_controller.pose_filter: false}
  options_on: {vfo_controller.pose_filter: true, vfo_controller.zone_hysteresis: 0.01}
