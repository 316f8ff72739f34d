# Local parallel sweeps (the default of conf/train.yaml): joblib, one job per core.
defaults:
  - joblib
n_jobs: 2
