# The pipeline (DESIGN section 2). Each stage is a thin Hydra entry point; its configs are deps.
# `dvc plots show`: accuracy against cost of Table 1, and the figures of the sweep and the closed loop.
plots:
  - reports/plots/table1.json:
      x: macs
      y: val_rmse_mm
      title: "Table 1: validation RMSE [mm] against multiply-accumulates"
  - reports/figures/sweep
  - reports/figures/closedloop
stages:
  simulate:
    cmd: python pipelines/simulate.py profile=${profile}
    deps:
      - pipelines/simulate.py
      - src/smasense/rig
      - src/smasense/logs
      - conf/simulate.yaml
      - conf/rig
      - conf/wire
      - conf/material
      - conf/excitation
      - data/reference/flexinol_isobaric
    params:
      - profile
      - conf/profile/${profile}.yaml:
          - simulate
    outs:
      - data/raw
      - reports/figures/simulate
    metrics:
      - reports/simulate.json:
          cache: false
  ingest:
    cmd: python pipelines/ingest.py
    deps:
      - pipelines/ingest.py
      - src/smasense/logs
      - conf/ingest.yaml
      - data/raw
    outs:
      - data/interim
    metrics:
      - reports/ingest.json:
          cache: false
  preprocess:
    cmd: python pipelines/preprocess.py
    deps:
      - pipelines/preprocess.py
      - src/smasense/features
      - conf/preprocess.yaml
      - conf/features
      - data/interim
    outs:
      - data/processed
      - reports/figures/preprocess
    metrics:
      - reports/preprocess.json:
          cache: false
  sweep:
    cmd: python pipelines/train.py -m "model=glob(nn*)" wire=type1 profile=${profile}
    deps:
      - pipelines/train.py
      - src/smasense/nets
      - src/smasense/export/onnx_export.py
      - src/smasense/profiling/latency.py
      - src/smasense/profiling/embedded_estimate.py
      - conf/train.yaml
      - conf/model
      - data/processed/type1
    params:
      - profile
      - conf/profile/${profile}.yaml:
          - train
    outs:
      - models/type1
  crosswire:
    cmd: python pipelines/crosswire.py profile=${profile}
    deps:
      - pipelines/crosswire.py
      - src/smasense/nets
      - conf/crosswire.yaml
      - conf/train.yaml
      - conf/model/nn10.yaml
      - models/type1
      - data/processed
    params:
      - profile
      - conf/profile/${profile}.yaml:
          - train
          - crosswire
    outs:
      - models/type2
      - models/type3
      - reports/crosswire.md:
          cache: false
    metrics:
      - reports/crosswire.json:
          cache: false
  export:
    cmd: python pipelines/export.py profile=${profile}
    deps:
      - pipelines/export.py
      - src/smasense/export
      - src/smasense/profiling/cortex_m7.py
      - conf/export.yaml
      - models/type1
      - models/type2
      - models/type3
      - data/processed
      - data/interim
    params:
      - profile
      - conf/profile/${profile}.yaml:
          - export
    outs:
      - models/exports
      - reports/export.md:
          cache: false
    metrics:
      - reports/export.json:
          cache: false
      - reports/mcu_profile.json:
          cache: false
  table1:
    cmd: python pipelines/table1.py table1.wire=type1 profile=${profile}
    deps:
      - pipelines/table1.py
      - src/smasense/nets/table1.py
      - conf/table1.yaml
      - models/type1
      - reports/mcu_profile.json
    params:
      - profile
    outs:
      - reports/figures/sweep
      - reports/plots/table1.json:
          cache: false
      - reports/table1.md:
          cache: false
    metrics:
      - reports/table1.json:
          cache: false
  closedloop:
    cmd: python pipelines/closed_loop.py profile=${profile}
    deps:
      - pipelines/closed_loop.py
      - src/smasense/control
      - src/smasense/rig
      - conf/closedloop.yaml
      - conf/controller
      - conf/scenario
      - models/exports
      - data/processed
    params:
      - profile
      - conf/profile/${profile}.yaml:
          - closedloop
    outs:
      - reports/figures/closedloop
      - reports/closed_loop.md:
          cache: false
    metrics:
      - reports/closed_loop.json:
          cache: false
  report:
    cmd: python pipelines/report.py
    deps:
      - pipelines/report.py
      - src/smasense/report.py
      - conf/report.yaml
      - reports/simulate.json
      - reports/ingest.json
      - reports/table1.md
      - reports/crosswire.md
      - reports/export.md
      - reports/closed_loop.md
      - models/exports
    outs:
      - reports/REPORT.md:
          cache: false
    metrics:
      - reports/report.json:
          cache: false
