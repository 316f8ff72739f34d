# `python pipelines/simulate.py` -- the simulated rig writes raw logs for every wire in `simulate.wires`.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [simulate, wires, specimen, rig, excitation, profile.name]

tracking:
  experiment: simulate

hydra:
  help:
    header: |-
      simulate: the simulated SMA rig. For every wire in simulate.wires, independent train, validation and
      test characterization runs (the seed's random-amplitude, random-frequency current) written as raw
      logs to data/raw/<wire>/ (CSV of ADC counts + run card), with figures and an MLflow run.
