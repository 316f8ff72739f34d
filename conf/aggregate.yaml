# `python pipelines/aggregate.py` -- closed-loop data aggregation: closed-loop runs as training logs, NN10 retrained.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [aggregate, closedloop, controllers, scenarios, rig, wires, features, ingest, preprocess, train, models, export, baselines, profile.name]

tracking:
  experiment: aggregate

hydra:
  help:
    header: |-
      aggregate: closed-loop data aggregation. Every controller runs with laser feedback over training-only
      targets; the runs become raw logs (run card source: closed_loop) in aggregate.raw_dir, go through the
      normal ingest into the training split; NN10 is retrained, exported and evaluated on self-sensing, for
      aggregate.rounds rounds; the estimate error per controller per round in reports/aggregate.json.
