# The pipeline (DESIGN section 2). Each stage is a thin Hydra entry point that reads the pipeline parameters from
# params.yaml (paths.params_file=params.yaml). `dvc exp run` composes params.yaml from conf/pipeline.yaml with any
# `-S key=value` Hydra overrides (.dvc/config: hydra.enabled); `dvc repro` uses it as it stands. A stage's
# `params` are the sections it reads, the same as `pipeline_sections` in its conf/<stage>.yaml (a test keeps the
# two equal), so changing a parameter reruns exactly the stages that read it.
#   dvc exp run -S train.lr=3e-3      dvc exp run -S models.nn10.h1.units=24      dvc exp run -S profile=smoke
# Each stage depends on every project module its script imports, transitively (tests/test_dvc_deps.py derives
# them and fails on a gap), so a change to shared code (config.py, tracking/, util/) reruns what runs it.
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
    cmd: python pipelines/simulate.py paths.params_file=params.yaml
    deps:
      - pipelines/simulate.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/rig
      - src/smasense/logs
      - conf/simulate.yaml
      - data/reference/flexinol_isobaric
    params:
      - simulate
      - wires
      - specimen
      - rig
      - excitation
      - profile.name
    outs:
      - data/raw
      - reports/figures/simulate
    metrics:
      - reports/simulate.json:
          cache: false
  ingest:
    cmd: python pipelines/ingest.py paths.params_file=params.yaml
    deps:
      - pipelines/ingest.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/tracking
      - src/smasense/logs
      - conf/ingest.yaml
      - data/raw
    params:
      - ingest
    outs:
      - data/interim
    metrics:
      - reports/ingest.json:
          cache: false
  preprocess:
    cmd: python pipelines/preprocess.py paths.params_file=params.yaml
    deps:
      - pipelines/preprocess.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/logs
      - src/smasense/features
      - conf/preprocess.yaml
      - data/interim
    params:
      - preprocess
      - features
    outs:
      - data/processed
      - reports/figures/preprocess
    metrics:
      - reports/preprocess.json:
          cache: false
  sweep:
    cmd: python pipelines/train.py -m "model=glob(nn*)" wire=type1 paths.params_file=params.yaml
    deps:
      - pipelines/train.py
      - src/hydra_plugins   # the sweeper (conf/train.yaml hydra.sweeper)
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/features
      - src/smasense/logs
      - src/smasense/export/__init__.py
      - src/smasense/profiling/__init__.py
      - src/smasense/nets
      - src/smasense/export/onnx_export.py
      - src/smasense/profiling/latency.py
      - src/smasense/profiling/embedded_estimate.py
      - conf/train.yaml
      - data/processed/type1
    params:
      - train
      - models              # the architectures of Table 1, which the sweep runs over (conf/model/)
      - profile.name
    outs:
      - models/type1
  crosswire:
    cmd: python pipelines/crosswire.py paths.params_file=params.yaml
    deps:
      - pipelines/crosswire.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/targets.py
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/features
      - src/smasense/logs
      - src/smasense/export/__init__.py
      - src/smasense/export/onnx_export.py
      - src/smasense/profiling/__init__.py
      - src/smasense/profiling/latency.py
      - src/smasense/profiling/embedded_estimate.py
      - src/smasense/nets
      - conf/crosswire.yaml
      - conf/train.yaml
      - models/type1
      - data/processed
    params:
      - crosswire
      - baselines
      - train
      - models
      - profile.name
    outs:
      - models/type2
      - models/type3
      - reports/crosswire.md:
          cache: false
    metrics:
      - reports/crosswire.json:
          cache: false
  export:
    cmd: python pipelines/export.py paths.params_file=params.yaml
    deps:
      - pipelines/export.py
      - src/smasense/targets.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/features
      - src/smasense/logs
      - src/smasense/nets
      - src/smasense/profiling
      - src/smasense/export
      - conf/export.yaml
      - models/type1
      - models/type2
      - models/type3
      - data/processed
      - data/interim
    params:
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
    cmd: python pipelines/table1.py paths.params_file=params.yaml
    deps:
      - pipelines/table1.py
      - src/smasense/logs/__init__.py
      - src/smasense/logs/calibration.py
      - src/smasense/logs/errors.py
      - src/smasense/logs/ingest.py
      - src/smasense/logs/reader.py
      - src/smasense/logs/runcard.py
      - src/smasense/logs/schema.py
      - src/smasense/logs/validate.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/targets.py
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/nets/__init__.py
      - src/smasense/nets/figures.py
      - src/smasense/nets/table1.py
      - conf/table1.yaml
      - src/smasense/nets/baselines.py
      - src/smasense/nets/judged.py        # the verdicts re-evaluate the saved networks
      - src/smasense/nets/train.py
      - src/smasense/nets/architectures.py
      - src/smasense/nets/layers.py
      - src/smasense/nets/module.py
      - src/smasense/export/__init__.py
      - src/smasense/export/onnx_export.py
      - src/smasense/profiling/__init__.py
      - src/smasense/profiling/embedded_estimate.py
      - src/smasense/profiling/latency.py
      - src/smasense/features
      - models/type1
      - data/processed/type1
      - reports/mcu_profile.json
    params:
      - table1
      - baselines
      - profile.name
    outs:
      - reports/figures/sweep
      - reports/plots/table1.json:
          cache: false
      - reports/table1.md:
          cache: false
    metrics:
      - reports/table1.json:
          cache: false
  tune:
    cmd: python pipelines/tune.py paths.params_file=params.yaml
    deps:
      - pipelines/tune.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/plotting.py
      - src/smasense/targets.py
      - src/smasense/export/__init__.py
      - src/smasense/export/c_build.py
      - src/smasense/export/onnx_export.py
      - src/smasense/features/__init__.py
      - src/smasense/features/electrical.py
      - src/smasense/features/figures.py
      - src/smasense/features/filter.py
      - src/smasense/features/normalization.py
      - src/smasense/features/preprocess.py
      - src/smasense/features/segments.py
      - src/smasense/features/windows.py
      - src/smasense/logs
      - src/smasense/nets/__init__.py
      - src/smasense/nets/baselines.py
      - src/smasense/profiling/__init__.py
      - src/smasense/profiling/latency.py
      - src/smasense/tracking/__init__.py
      - src/smasense/tracking/mlflow_utils.py
      - src/smasense/util
      - src/smasense/control
      - src/smasense/nets/__init__.py
      - src/smasense/nets/baselines.py
      - src/smasense/rig
      - conf/tune.yaml
      - data/processed/type1
      - models/exports/type1   # the trials' self-sensing loop runs the closed loop's estimator (tune.feedback):
      - models/aggregate       # the sweep's export or the aggregate's (closedloop.estimator_source)
    params:
      - tune
      - closedloop
      - controllers
      - scenarios
      - rig
      - wires
      - baselines
    outs:
      - models/tuned
    metrics:
      - reports/tune.json:
          cache: false
  aggregate:
    cmd: python pipelines/aggregate.py paths.params_file=params.yaml
    deps:
      - pipelines/aggregate.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/plotting.py
      - src/smasense/targets.py
      - src/smasense/profiling
      - src/smasense/tracking
      - src/smasense/util
      - src/smasense/control
      - src/smasense/rig
      - src/smasense/logs
      - src/smasense/features
      - src/smasense/nets
      - src/smasense/export
      - conf/aggregate.yaml
      - conf/ingest.yaml       # the stages' configs it composes for its retraining round
      - conf/preprocess.yaml
      - conf/train.yaml
      - conf/export.yaml
      - data/raw/type1
      - data/processed/type1
      - models/exports/type1
    params:
      - aggregate
      - closedloop
      - controllers
      - scenarios
      - rig
      - wires
      - features
      - ingest
      - preprocess
      - train
      - models
      - export
      - baselines
      - profile.name
    outs:
      - data/aggregate
      - models/aggregate
    metrics:
      - reports/aggregate.json:
          cache: false
  calibrate:
    cmd: python pipelines/calibrate.py paths.params_file=params.yaml
    deps:
      - pipelines/calibrate.py
      - src/smasense/targets.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/plotting.py
      - src/smasense/nets
      - src/smasense/features
      - src/smasense/export
      - src/smasense/rig
      - src/smasense/logs
      - src/smasense/profiling
      - src/smasense/tracking
      - src/smasense/util
      - conf/calibrate.yaml
      - conf/train.yaml
      - models/type1
      - models/type2
      - models/type3
      - data/processed
      - data/interim
    params:
      - calibrate
      - baselines
      - train
      - models
      - wires
      - rig
      - export
      - profile.name
    outs:
      - models/calibrate
      - reports/figures/calibrate
      - reports/calibrate.md:
          cache: false
    metrics:
      - reports/calibrate.json:
          cache: false
  closedloop:
    cmd: python pipelines/closed_loop.py paths.params_file=params.yaml
    deps:
      - pipelines/closed_loop.py
      - src/smasense/export/onnx_export.py
      - src/smasense/features/__init__.py
      - src/smasense/features/electrical.py
      - src/smasense/features/figures.py
      - src/smasense/features/filter.py
      - src/smasense/features/normalization.py
      - src/smasense/features/preprocess.py
      - src/smasense/features/segments.py
      - src/smasense/features/windows.py
      - src/smasense/profiling/__init__.py
      - src/smasense/profiling/latency.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/targets.py
      - src/smasense/plotting.py
      - src/smasense/tracking
      - src/smasense/logs
      - src/smasense/export/__init__.py
      - src/smasense/export/c_build.py
      - src/smasense/control
      - src/smasense/nets/__init__.py
      - src/smasense/nets/baselines.py
      - src/smasense/rig
      - conf/closedloop.yaml
      - models/exports
      - models/aggregate
      - models/tuned
      - data/processed
    params:
      - closedloop
      - controllers
      - scenarios
      - rig
      - wires
      - baselines
    outs:
      - reports/figures/closedloop
      - reports/closed_loop.md:
          cache: false
    metrics:
      - reports/closed_loop.json:
          cache: false
  report:
    # also rewrites README's results block between its markers (README is git's, not an output)
    cmd: python pipelines/report.py paths.params_file=params.yaml
    deps:
      - pipelines/report.py
      - src/smasense/__init__.py
      - src/smasense/cli.py
      - src/smasense/config.py
      - src/smasense/errors.py
      - src/smasense/paths.py
      - src/smasense/util
      - src/smasense/targets.py
      - src/smasense/report.py
      - conf/report.yaml
      - reports/simulate.json
      - reports/ingest.json
      - reports/table1.md
      - reports/crosswire.md
      - reports/calibrate.md
      - reports/export.md
      - reports/closed_loop.md
      - models/exports
    params:
      - report
      - export.tolerance_mm   # README's results table states them
    outs:
      - reports/REPORT.md:
          cache: false
    metrics:
      - reports/report.json:
          cache: false
