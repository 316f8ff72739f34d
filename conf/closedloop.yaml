# `python pipelines/closed_loop.py` -- controllers x feedback source x scenarios on the simulated rig.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [closedloop, controllers, scenarios, rig, wires, baselines]   # baselines: the inverse models (control/inverse_scores.py)
# The names this stage chooses and where their valid choices are: an unknown one stops it before any work
# (smasense.config.check_names).
name_choices: {closedloop.main_wire: wires, closedloop.wires: wires, closedloop.estimator: models,
               closedloop.controllers: controllers, closedloop.all_wire_controllers: controllers,
               closedloop.scenarios: scenarios, closedloop.all_wire_scenarios: scenarios,
               closedloop.plot_scenarios: scenarios, closedloop.feedback: [laser, self_sensing]}

tracking:
  experiment: closedloop

hydra:
  help:
    header: |-
      closedloop: the simulated rig stepped at 1 kHz under each controller (conf/controller/), with feedback from
      the laser or from the exported self-sensing C model, over each scenario (conf/scenario/); metrics against
      the true displacement in reports/closed_loop.{json,md}, tracking figures and MLflow.
