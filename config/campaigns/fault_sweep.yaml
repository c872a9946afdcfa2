# Fault sweep (docs/robustness.md): one fault varied at a time from the paper's conditions, on the
# same 60 random scenes for every level, starts outside every D (so the closest approach
# is the controller's doing). test_campaign pins the levels (the README's fault-sweep
# table names them).
#   vfo_avoid campaign config/campaigns/fault_sweep.yaml --out runs/fault_sweep
description: One fault at a time, 60 random scenes per level, starts outside every D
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
    mtv3_emulator.transport_delay: [0.0, 0.022, 0.05, 0.075, 0.1]
    mtv3_emulator.frame_loss: [0.0, 0.01, 0.05, 0.1, 0.2]
    mtv3_emulator.pose_noise_xy: [0.0, 0.002, 0.005, 0.01, 0.02]
    mtv3_emulator.pose_noise_theta: [0.0, 0.005, 0.01, 0.02, 0.05]
    mtv3_emulator.pose_latency: [0.0, 0.02, 0.05, 0.1]
    mtv3_emulator.pose_drop: [0.0, 0.05, 0.1, 0.2, 0.4]
