# Item 7 of issue 23, part 1 of 2: the noisy Monte-Carlo on the generic diff-drive plant
# with config/robot.yaml's options (config/robot_scenes.yaml): random scenes that keep A1
# and A3 (freeze modes cycling none, jump, resume; starts mostly behind an obstacle, inside
# D too), at 2 mm / 0.005 rad and 5 mm / 0.01 rad of odometry noise. Part 2,
# robot_montecarlo_crossing.yaml, puts an obstacle on the reference (A1 violated, head-on).
# The reference runs 40 s and then rests at its end, where the robot is to arrive; the run
# lasts 60 s: a robot still going round an obstacle at 40 s has 20 s more, and one that
# stalls before the reference ends has been stalled 2 x progress_timeout by the end.
# Judged on the true motion by python -m benchmarks.robot: collisions, the final error to
# p_d (to the held reference in resume), turns_in_place, the progress monitor's flag.
#   vfo_avoid campaign config/campaigns/robot_montecarlo.yaml --out runs/robot_montecarlo
description: Noisy Monte-Carlo on the diff-drive plant with robot.yaml, A1 kept
seed: 231
scenes: 500
base: ../robot_scenes.yaml
scene:
  generator: random
  max_obstacles: 6
  duration: 60.0
  reference_duration: 40.0
  start_outside_d: false
failure_when: [collision, not_converged]
variants:
  noise_2mm: {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005}
  noise_5mm: {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01}
