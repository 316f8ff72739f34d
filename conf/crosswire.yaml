# `python pipelines/crosswire.py` -- NN10 on the three wire types, transfer matrix, few-shot calibration.
defaults:
  - paths: default
  - tracking: mlflow
  - profile: full
  - override hydra/help: smasense
  - _self_

crosswire:
  wires: [type1, type2, type3]
  model: nn10
  reuse_trained: [type1]        # the sweep's NN10 for type 1 (trained with the same config)
  n_jobs: 2                     # trainings in parallel, one core each
  few_shot_source: type1
  few_shot_seconds: 60
  few_shot_train:               # both the fine-tuned and the from-scratch model
    windows_per_epoch: 20000
    max_epochs: ${profile.crosswire.few_shot_max_epochs}
    patience: 5

tracking:
  experiment: crosswire

hydra:
  help:
    header: |-
      crosswire: NN10 trained on each wire type (models/<wire>/nn10), the 3x3 transfer matrix (model of wire i
      unchanged on wire j), and few-shot calibration of the type-1 model on 60 s of another wire against training
      from scratch on the same 60 s; reports/crosswire.{json,md} and MLflow (experiment crosswire).
