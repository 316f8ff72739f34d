# `python pipelines/train.py` -- one self-sensing network (model) on one wire; `-m` sweeps.
#   python pipelines/train.py model=nn10 wire=type1
#   python pipelines/train.py -m 'model=glob(nn*)' wire=type1      # the Table 1 sweep, 2 parallel jobs
defaults:
  - paths: default
  - tracking: mlflow
  - profile: full
  - wire: type1
  - model: nn10
  - override hydra/launcher: local_parallel
  - override hydra/help: smasense
  - _self_

train:
  seed: 0
  lr: 1.0e-3                  # seed: Adam, alpha 0.001, beta1 0.9, beta2 0.999
  betas: [0.9, 0.999]
  batch_size: 256
  windows_per_epoch: ${profile.train.windows_per_epoch}   # a fresh random draw of training windows per epoch
  max_epochs: ${profile.train.max_epochs}
  patience: ${profile.train.patience}                     # early stopping on the validation loss
  val_stride: 10              # validate on every 10th window (neighbours are nearly identical)
  eval_batch_size: 8192
  num_threads: 1              # per job: the joblib launcher runs one job per core
  latency_calls: ${profile.train.latency_calls}
  progress_bar: true

tracking:
  experiment: sweep

hydra:
  callbacks:
    mlflow_sweep:
      _target_: smasense.tracking.hydra_callbacks.MlflowSweepCallback
  run:
    dir: outputs/train/${wire.name}-${model.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}-${model.name}
  help:
    header: |-
      train: one self-sensing network of the seed's Table 1 (`model`, conf/model/) on one wire (`wire`), trained
      with Adam and early stopping on processed data (data/processed/<wire>/); writes models/<wire>/<model>/
      (checkpoint, model.pt, model.onnx, predictions, model_card.json) and an MLflow run (experiment `sweep`).
      With -m, a Hydra multirun: e.g. -m 'model=glob(nn*)' runs the whole table, two jobs at a time.
