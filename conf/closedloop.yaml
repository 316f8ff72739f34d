# `python pipelines/closed_loop.py` -- controllers x feedback source x scenarios on the simulated rig.
defaults:
  - paths: default
  - tracking: mlflow
  - profile: full
  - rig: stm32h743
  - wire@wires.type1: type1
  - wire@wires.type2: type2
  - wire@wires.type3: type3
  - controller@controllers.pi_feedforward: pi_feedforward
  - controller@controllers.sliding_mode_nn: sliding_mode_nn
  - controller@controllers.nn_direct_online: nn_direct_online
  - controller@controllers.preisach_mrac: preisach_mrac
  - scenario@scenarios.paper_multisine: paper_multisine
  - scenario@scenarios.sine_15s: sine_15s
  - scenario@scenarios.sine_30s: sine_30s
  - scenario@scenarios.sine_60s: sine_60s
  - scenario@scenarios.sine_120s: sine_120s
  - scenario@scenarios.staircase_load: staircase_load
  - scenario@scenarios.step: step
  - scenario@scenarios.ambient_18C: ambient_18C
  - scenario@scenarios.ambient_28C: ambient_28C
  - scenario@scenarios.noise_x2: noise_x2
  - scenario@scenarios.preload_120: preload_120
  - override hydra/help: smasense
  - _self_

closedloop:
  main_wire: type1
  wires: [type1, type2, type3]
  controllers: [pi_feedforward, sliding_mode_nn, nn_direct_online, preisach_mrac]
  scenarios: ${profile.closedloop.scenarios}
  all_wire_controllers: [pi_feedforward]       # on every wire: the paper's controller ...
  all_wire_scenarios: [paper_multisine]        # ... on the paper's scenario
  feedback: [laser, self_sensing]
  estimator: nn10                              # models/exports/<wire>/nn10/c: the exported C streaming API
  duration_scale: ${profile.closedloop.duration_scale}
  warmup_s: 2.0
  seed: 11
  plot_scenarios: [paper_multisine, step, staircase_load]
  monitor:                                     # plausibility of the self-sensing estimate
    range_margin: 0.3                          # R and P within the training range +-30 % (a step to full
                                               # current on a cold wire gives ~20 % more power than training saw)
    max_rate_mm_per_s: 50.0                    # faster than the actuator can move
    fallback_mA: 0.0                           # safe current: the wire cools to its cold position
    holdoff_s: 0.5

tracking:
  experiment: closedloop

hydra:
  help:
    header: |-
      closedloop: the simulated rig stepped at 1 kHz under each controller (conf/controller/), with feedback from
      the laser or from the exported self-sensing C model, over each scenario (conf/scenario/); metrics against
      the true displacement in reports/closed_loop.{json,md}, tracking figures and MLflow.
