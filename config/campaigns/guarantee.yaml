# The continuous-time check of the guarantee: 500 random scenes (1-10 obstacles, A1 and A3
# hold, references forward and backward, starts anywhere outside Delta, Gamma included),
# each run at the paper's two wheel limits, 10 and 40 rad/s: 1,000 runs, judged on the
# ground truth at every 512 Hz drive step (collisions, true clearance) and on the true pose
# (convergence within 20 s of the last exit from Gamma).
#   vfo_avoid campaign config/campaigns/guarantee.yaml --out runs/guarantee
description: 1,000 runs on the ground truth, starts in Gamma, both directions, omega_max 10 and 40
seed: 11
scenes: 500
scene:
  generator: random
  max_obstacles: 10
  duration: 60.0
  start_outside_d: false
variants:
  omega_max_10: {vfo_controller.omega_wheel_max: 10.0}
  omega_max_40: {vfo_controller.omega_wheel_max: 40.0}
