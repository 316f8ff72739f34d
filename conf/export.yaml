# `python pipelines/export.py` -- ONNX and C export of every trained model, parity checks, Cortex-M7 profile.
defaults:
  - paths: default
  - tracking: mlflow
  - profile: full
  - override hydra/help: smasense
  - _self_

export:
  wires: null                 # null: every wire under models/
  models: null                # null: every trained model; or a list, e.g. [nn10]
  register: [nn10]            # registered in the MLflow model registry as smasense-<wire>-<model>
  tolerance_mm:               # max |difference| on the test data
    onnx_vs_torch: 1.0e-5
    c_net_vs_onnxruntime: 1.0e-4
    c_stream_vs_python: 1.0e-3
  mcu:
    enabled: auto             # auto: profile when arm-none-eabi-gcc and unicorn are there; true: require them
    models: ${profile.export.mcu_models}   # null: all exported models
    emx: ${profile.export.emx}     # also compile the ONNX with emx-onnx-cgen at the same flags
    warmup_ticks: 1200        # streaming ticks before the counted one (the window must be full)

tracking:
  experiment: export

hydra:
  help:
    header: |-
      export: every trained model (models/<wire>/<arch>/) to ONNX with the normalization inside and to
      dependency-free C99 (network + 1 kHz streaming API), with parity against torch, onnxruntime and the Python
      pipeline, edge-input checks, and executed instructions on an emulated Cortex-M7; to models/exports/,
      reports/export.{json,md}, reports/mcu_profile.json and MLflow.
