# Item 7 of issue 23, part 2 of 2: the noisy Monte-Carlo on the generic diff-drive plant
# with config/robot.yaml's options (config/robot_scenes.yaml): random scenes with an
# obstacle put on the reference (A1 violated: head-on approaches; freeze modes alternating
# jump, resume), at 2 mm / 0.005 rad and 5 mm / 0.01 rad of odometry noise. Part 1,
# robot_montecarlo.yaml, keeps A1.
# The reference runs 40 s and then rests at its end, where the robot is to arrive; the run
# lasts 60 s: a robot still going round an obstacle at 40 s has 20 s more, and one that
# stalls before the reference ends has been stalled 2 x progress_timeout by the end.
# Judged on the true motion by python -m benchmarks.robot: collisions, the final error to
# p_d (to the held reference in resume), turns_in_place, the progress monitor's flag.
#   vfo_avoid campaign config/campaigns/robot_montecarlo_crossing.yaml --out runs/robot_montecarlo_crossing
description: Noisy Monte-Carlo on the diff-drive plant with robot.yaml, A1 violated (an obstacle on the reference)
seed: 232
scenes: 500
base: ../robot_scenes.yaml
scene:
  generator: crossing
  max_obstacles: 6
  duration: 60.0
  reference_duration: 40.0
failure_when: [collision, not_converged]
variants:
  noise_2mm: {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005}
  noise_5mm: {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01}
