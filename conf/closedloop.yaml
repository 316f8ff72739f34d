# `python pipelines/closed_loop.py` -- controllers x feedback source x scenarios on the simulated rig.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [closedloop, controllers, scenarios, rig, wires, baselines]   # baselines: the inverse models (control/inverse_scores.py)

tracking:
  experiment: closedloop

hydra:
  help:
    header: |-
      closedloop: the simulated rig stepped at 1 kHz under each controller (conf/controller/), with feedback from
      the laser or from the exported self-sensing C model, over each scenario (conf/scenario/); metrics against
      the true displacement in reports/closed_loop.{json,md}, tracking figures and MLflow.
