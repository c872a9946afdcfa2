# Deadlocks (docs/beyond_the_paper.md): scenes that violate A1 (an obstacle's zone D on the
# reference), with and without deadlock-free freezing (advance_out_of_d). Freeze modes
# alternate jump, resume. A deadlock: in Gamma for the last 10 s of the run.
#   vfo_avoid campaign config/campaigns/deadlocks.yaml --out runs/deadlocks
description: A1 violated, with and without deadlock-free freezing
seed: 3
scenes: 100
scene:
  generator: crossing
  max_obstacles: 3
  duration: 40.0
variants:
  without: {vfo_controller.advance_out_of_d: false}
  with: {vfo_controller.advance_out_of_d: true}
failure_when: [collision, deadlock]
