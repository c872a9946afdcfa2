# Safety and convergence with the options beyond the paper on: the same random scenes
# (starts outside every D) at the paper's 22 ms and at 60 ms of transport delay, the
# delay compensation assuming the true delay.
#   vfo_avoid campaign config/campaigns/options.yaml --out runs/options
description: Options beyond the paper on random scenes at 22 ms and 60 ms of delay
seed: 4
scenes: 150
scene:
  generator: random
  max_obstacles: 10
  duration: 60.0
  start_outside_d: true
variants:
  paper_22ms: {mtv3_emulator.transport_delay: 0.022}
  paper_60ms: {mtv3_emulator.transport_delay: 0.06}
  compensation_theta_a_rate_22ms: {mtv3_emulator.transport_delay: 0.022,
                                   vfo_controller.delay_compensation: true,
                                   vfo_controller.expected_delay: 0.022,
                                   vfo_controller.sampled_theta_a_rate: true}
  compensation_theta_a_rate_60ms: {mtv3_emulator.transport_delay: 0.06,
                                   vfo_controller.delay_compensation: true,
                                   vfo_controller.expected_delay: 0.06,
                                   vfo_controller.sampled_theta_a_rate: true}
  compensation_apf_limit_22ms: {mtv3_emulator.transport_delay: 0.022,
                                vfo_controller.delay_compensation: true,
                                vfo_controller.expected_delay: 0.022,
                                vfo_controller.sampled_apf_limit: true}
  compensation_apf_limit_60ms: {mtv3_emulator.transport_delay: 0.06,
                                vfo_controller.delay_compensation: true,
                                vfo_controller.expected_delay: 0.06,
                                vfo_controller.sampled_apf_limit: true}
