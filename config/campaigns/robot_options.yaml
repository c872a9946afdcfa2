# Item 6 of issue 23: each option beyond the paper alone on the paper's law, and
# config/robot.yaml's set ("robot": saddle_preempt, bounded_e_a, rest_hold and the pose
# filter with a 50 ms delay), on the generic diff-drive plant (config/robot_scenes.yaml:
# TurtleBot-class, 50 Hz odometry, a 50 ms lag) at odometry noise 0, 2 and 5 mm (0, 0.005
# and 0.01 rad). The scenes put an obstacle on a random reference (A1 violated: head-on
# approaches on curves, starts mostly behind an obstacle); every variant runs on the same
# scenes; the references end at rest at 40 s and the runs last 60 s (as the noisy
# Monte-Carlo, docs/robot.md "The horizon"). Judged on the true motion: collisions, the
# end error, turns_in_place, the progress monitor's worst level; stamped by
# python -m benchmarks.robot options into benchmarks/results/robot_options.json (the
# table of docs/robot.md).
#   vfo_avoid campaign config/campaigns/robot_options.yaml --out runs/robot_options
description: Options beyond the paper on the diff-drive plant at 0, 2 and 5 mm of noise
seed: 23
scenes: 50
base: ../robot_scenes.yaml
scene:
  generator: crossing
  max_obstacles: 3
  duration: 60.0
  reference_duration: 40.0
failure_when: [collision, not_converged]
variants:
  paper_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  zone_hysteresis_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.zone_hysteresis: 0.01}
  pose_filter_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: true}
  delay_compensation_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.delay_compensation: true, vfo_controller.expected_delay: 0.05}
  sampled_theta_a_rate_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.sampled_theta_a_rate: true}
  saddle_preempt_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: true, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  bounded_e_a_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: true, vfo_controller.pose_filter: false}
  rest_hold_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: true, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  robot_0mm:
    {mtv3_emulator.pose_noise_xy: 0.0, mtv3_emulator.pose_noise_theta: 0.0}
  paper_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  zone_hysteresis_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.zone_hysteresis: 0.01}
  pose_filter_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: true}
  delay_compensation_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.delay_compensation: true, vfo_controller.expected_delay: 0.05}
  sampled_theta_a_rate_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.sampled_theta_a_rate: true}
  saddle_preempt_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: true, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  bounded_e_a_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: true, vfo_controller.pose_filter: false}
  rest_hold_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: true, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  robot_2mm:
    {mtv3_emulator.pose_noise_xy: 0.002, mtv3_emulator.pose_noise_theta: 0.005}
  paper_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  zone_hysteresis_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.zone_hysteresis: 0.01}
  pose_filter_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: true}
  delay_compensation_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.delay_compensation: true, vfo_controller.expected_delay: 0.05}
  sampled_theta_a_rate_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false, vfo_controller.sampled_theta_a_rate: true}
  saddle_preempt_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: true, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  bounded_e_a_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: false, vfo_controller.bounded_e_a: true, vfo_controller.pose_filter: false}
  rest_hold_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01, vfo_controller.saddle_preempt: false, vfo_controller.rest_hold: true, vfo_controller.bounded_e_a: false, vfo_controller.pose_filter: false}
  robot_5mm:
    {mtv3_emulator.pose_noise_xy: 0.005, mtv3_emulator.pose_noise_theta: 0.01}
