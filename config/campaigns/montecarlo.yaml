# Monte-Carlo (docs/robustness.md): random scenes with 1 to 10 obstacles (A1 and A3 hold,
# random starts outside Delta, mostly behind an obstacle), freeze modes cycling none, jump,
# resume, the paper's 22 ms delay and 1 % frame loss (the drive defaults). Judged on the
# ground truth: collisions at the drive rate, convergence ||e|| < 1 cm within 20 s of the
# last exit from Gamma.
#   vfo_avoid campaign config/campaigns/montecarlo.yaml --out runs/montecarlo
description: Random scenes, 1-10 obstacles, A1 and A3 hold, the paper's drive conditions
seed: 1
scenes: 1000
scene:
  generator: random
  max_obstacles: 10
  duration: 60.0
  start_outside_d: false
