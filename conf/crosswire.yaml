# `python pipelines/crosswire.py` -- NN10 on the three wire types, transfer matrix, few-shot calibration.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [crosswire, baselines, train, models, profile.name]

tracking:
  experiment: crosswire

hydra:
  help:
    header: |-
      crosswire: NN10 trained on each wire type (models/<wire>/nn10), the 3x3 transfer matrix (model of wire i
      unchanged on wire j), and few-shot calibration of the type-1 model on 60 s of another wire against training
      from scratch on the same 60 s; reports/crosswire.{json,md} and MLflow (experiment crosswire).
