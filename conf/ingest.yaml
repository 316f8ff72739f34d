# `python pipelines/ingest.py` -- raw rig logs (simulated or real) to validated physical units.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [ingest]

tracking:
  experiment: ingest

hydra:
  help:
    header: |-
      ingest: every raw log under data/raw/<wire>/ (CSV or Parquet, ADC counts or physical units, each with
      its run card) is validated and converted to data/interim/<wire>/<run_id>.parquet. Unusable rows go to
      data/interim/quarantine/ with their reason; counts to reports/ingest.json and MLflow.
