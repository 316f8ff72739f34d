# `python pipelines/train.py` -- one self-sensing network (model) on one wire; `-m` sweeps.
#   python pipelines/train.py model=nn10 wire=type1
#   python pipelines/train.py -m 'model=glob(nn*)' wire=type1      # the Table 1 sweep, 2 parallel jobs
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - wire: type1       # which wire's processed data (data/processed/<wire>/) to train on
  - model: nn10
  - override hydra/launcher: local_parallel
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [train, profile.name, model]   # the wire's name is a tag; its data is a dep
# The chosen `model` (a group the sweep runs over) is the pipeline's `models.<name>`: under DVC, params.yaml's
# entry (dvc exp run -S models.nn10.h1.units=24), unless the command line sets model.* itself.
pipeline_choices: {model: models}

tracking:
  experiment: sweep

hydra:
  callbacks:
    mlflow_sweep:
      _target_: smasense.tracking.hydra_callbacks.MlflowSweepCallback
  sweeper:   # the basic sweeper, composing only each batch's first job up front (~0.6 s a job saved)
    _target_: hydra_plugins.smasense_sweeper.sweeper.FirstJobCheckedSweeper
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
