# `python pipelines/table1.py` -- the reproduced Table 1 from the trained models' cards.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [table1, baselines, profile.name]

tracking:
  experiment: sweep

hydra:
  help:
    header: |-
      table1: collects models/<wire>/*/model_card.json into reports/table1.json and reports/table1.md (beside the
      paper's figures, with its claims checked), the accuracy-versus-cost and NN5-vs-NN10 figures, and MLflow.
