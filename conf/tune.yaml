# `python pipelines/tune.py` -- the controllers' gains tuned with Optuna on the tuning scenario (laser feedback).
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [tune, closedloop, controllers, scenarios, rig, wires, baselines]   # baselines: the feedforward's choice

tracking:
  experiment: tune

hydra:
  help:
    header: |-
      tune: each controller's gains tuned for the simulated plant with Optuna (TPE), laser feedback, on the
      tuning scenario tune.scenario (never one the closed loop evaluates on); the tuned gains go to
      closedloop.tuned_gains_file and reports/tune.json, the seeds' gains stay in conf/controller/.
