# Moving obstacles (issue 27), crossing: the diff-drive robot of config/robot_crossing.yaml
# (plant diff_drive: 50 ms lag, 50 Hz odometry with 2 mm / 0.005 rad noise) follows a
# straight Path; one obstacle (r = 0.1 m) crosses it and is on the path (within
# 5 cm) when p_d passes there, 8-12 s after the start. Each scene draws the reference speed
# (0.1-0.3 m/s), the obstacle's speed (0.05-0.3 m/s), the command delay (0-0.1 s) and the
# zone width R - r (0.1-0.3 m). The same scenes and seeds run with the law that takes the
# velocities and with the same law treating every list as static (republished at 10 Hz
# with current positions either way). Judged on the ground truth: collisions and the true
# clearance at every drive step against the moving zones.
#   vfo_avoid campaign config/campaigns/moving_crossing.yaml --out runs/moving_crossing
description: Moving obstacle, crossing, law with velocities against static lists
seed: 27
scenes: 1000
base: ../robot_crossing.yaml
scene:
  generator: moving
  motion: crossing
  robot_speed: [0.1, 0.3]
  obstacle_speed: [0.05, 0.3]
  delay: [0.0, 0.1]
  zone_width: [0.1, 0.3]
variants:
  velocity: {vfo_controller.obstacle_velocity: true}
  static: {vfo_controller.obstacle_velocity: false}
failure_when: [collision]
