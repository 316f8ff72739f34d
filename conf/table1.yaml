# `python pipelines/table1.py` -- the reproduced Table 1 from the trained models' cards.
defaults:
  - paths: default
  - tracking: mlflow
  - profile: full
  - override hydra/help: smasense
  - _self_

table1:
  wire: type1

tracking:
  experiment: sweep

hydra:
  help:
    header: |-
      table1: collects models/<wire>/*/model_card.json into reports/table1.json and reports/table1.md (beside the
      paper's figures, with its claims checked), the accuracy-versus-cost and NN5-vs-NN10 figures, and MLflow.
