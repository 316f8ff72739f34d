# `python pipelines/report.py` -- reports/REPORT.md from every stage's report.
defaults:
  - paths: default
  - pipeline          # every parameter of the pipeline: conf/pipeline.yaml
  - names             # the names it chooses and their valid choices: conf/names.yaml
  - override hydra/help: smasense
  - _self_

# The sections this stage reads: its MLflow params and config_hash, and its params in dvc.yaml
# (tests/test_pipeline_config.py keeps the two equal).
pipeline_sections: [report, export.tolerance_mm]   # README's results table states the parity tolerances

hydra:
  help:
    header: |-
      report: reports/REPORT.md with the reproduced Table 1, the cross-wire table, export and embedded profile, the
      Table 2-style closed-loop tables (each beside the paper's figures) and the figures; reports/report.json names
      the reported model (ONNX hash, MLflow run).
