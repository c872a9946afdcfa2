# Controllers compared on the same random scenes through the same plant (MTV3 drive,
# 22 ms delay, 1 % frame loss): the paper's law, each option beyond the paper, and two
# classic baselines with a stop-at-obstacle rule (control/baselines.py). Starts outside
# every D, so the closest approach is the controller's doing, not the start's.
#   vfo_avoid campaign config/campaigns/controllers.yaml --out runs/controllers
description: The paper's law, the options beyond it and two baselines on the same scenes
seed: 4
scenes: 200
scene:
  generator: random
  max_obstacles: 10
  duration: 60.0
  start_outside_d: true
variants:
  paper: {vfo_controller.advance_out_of_d: false}
  deadlock_free: {vfo_controller.advance_out_of_d: true}
  delay_compensation: {vfo_controller.delay_compensation: true}
  sampled_apf_limit: {vfo_controller.sampled_apf_limit: true}
  sampled_theta_a_rate: {vfo_controller.sampled_theta_a_rate: true}
  all_options:
    vfo_controller.delay_compensation: true
    vfo_controller.sampled_apf_limit: true
    vfo_controller.sampled_theta_a_rate: true
  vfo_stop: {law.controller: vfo_stop}
  kanayama: {law.controller: kanayama}
