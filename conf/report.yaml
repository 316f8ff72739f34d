# `python pipelines/report.py` -- reports/REPORT.md from every stage's report.
defaults:
  - paths: default
  - override hydra/help: smasense
  - _self_

report:
  wire: type1
  model: nn10

hydra:
  help:
    header: |-
      report: reports/REPORT.md with the reproduced Table 1, the cross-wire table, export and embedded profile, the
      Table 2-style closed-loop tables (each beside the paper's figures) and the figures; reports/report.json names
      the reported model (ONNX hash, MLflow run).
