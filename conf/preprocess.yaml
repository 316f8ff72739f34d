# `python pipelines/preprocess.py` -- filtered R, P and D, input windows, splits, normalization.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [preprocess, features]

tracking:
  experiment: preprocess

hydra:
  help:
    header: |-
      preprocess: for every wire, R = v/i and P = v*i (with the low-current policy), the causal half-Gaussian
      filter (seed eqs. 4-5) on R, P and D, the input windows (10 samples 100 ms apart), splits by run and the
      normalization fitted on the training runs, to data/processed/<wire>/.
