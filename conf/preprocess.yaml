# `python pipelines/preprocess.py` -- filtered R, P and D, input windows, splits, normalization.
defaults:
  - paths: default
  - tracking: mlflow
  - features: default
  - override hydra/help: smasense
  - _self_

preprocess:
  wires: null                 # null: every wire under data/interim/

tracking:
  experiment: preprocess

hydra:
  help:
    header: |-
      preprocess: for every wire, R = v/i and P = v*i (with the low-current policy), the causal half-Gaussian
      filter (seed eqs. 4-5) on R, P and D, the input windows (10 samples 100 ms apart), splits by run and the
      normalization fitted on the training runs, to data/processed/<wire>/.
