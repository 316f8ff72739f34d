# `python pipelines/calibrate.py` -- the shared multi-wire model, learning curves, calibrated exports;
# `python pipelines/calibrate.py wire=<name> seconds=<s>` -- calibrate one wire (seconds=0: zero-shot).
defaults:
  - paths: default
  - tracking: mlflow
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - wire: null            # `wire=<name>`: calibrate only this wire (conf/wire/<name>.yaml)
  - override hydra/help: smasense
  - _self_

seconds: 60           # with `wire=`: seconds of laser data of the calibration excitation (0: zero-shot)
R_cold_ohm: null       # with `wire=` and seconds=0: a new wire's cold-resistance reading [ohm]; no logs needed,
                       # the zero-shot export is written unscored (no laser data)
ambient_C: null        # with R_cold_ohm: the run's ambient temperature [C] (null: the rig's, conf/rig)

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [calibrate, baselines, train, models, wires, rig, export, profile.name]

tracking:
  experiment: calibrate

hydra:
  help:
    header: |-
      calibrate: one self-sensing network for every wire. Trains the shared model (calibrate.model) on
      calibrate.shared_wires in wire-normalized units (R/R_cold, P/P_scale, D as strain: laser-free
      constants), never on calibrate.validation_wires or calibrate.blind_wires; per wire, zero-shot and few-shot (15-120 s of laser data)
      learning curves beside the baselines and the per-wire NN10; calibrated exports (ONNX + C with the
      per-wire constants as streaming-API parameters) in models/calibrate/exports/<wire>/;
      reports/calibrate.{json,md}. With wire=<name> seconds=<s>: that wire's calibrated export only.
