# A random search over the VFO gains on experiment 1's gains and drive: 30 gain pairs,
# each on the same 20 random scenes.
#   vfo_avoid campaign config/campaigns/gains.yaml --out runs/gains
description: Random VFO gains k1, kp on random scenes
seed: 5
scenes: 20
base: ../experiment1.yaml
scene:
  generator: random
  max_obstacles: 5
  duration: 40.0
sweep:
  mode: random
  samples: 30
  parameters:
    vfo_controller.k1: {log_uniform: [0.5, 8.0]}
    vfo_controller.kp: {log_uniform: [0.3, 3.0]}
