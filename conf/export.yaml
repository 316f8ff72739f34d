# `python pipelines/export.py` -- ONNX and C export of every trained model, parity checks, Cortex-M7 profile.
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [export]

tracking:
  experiment: export

hydra:
  help:
    header: |-
      export: every trained model (models/<wire>/<arch>/) to ONNX with the normalization inside and to
      dependency-free C99 (network + 1 kHz streaming API), with parity against torch, onnxruntime and the Python
      pipeline, edge-input checks, and executed instructions on an emulated Cortex-M7; to models/exports/,
      reports/export.{json,md}, reports/mcu_profile.json and MLflow.
