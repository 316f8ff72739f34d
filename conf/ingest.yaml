# `python pipelines/ingest.py` -- raw rig logs (simulated or real) to validated physical units.
defaults:
  - paths: default
  - tracking: mlflow
  - override hydra/help: smasense
  - _self_

ingest:
  wires: null                 # null: every folder under data/raw/; or a list, e.g. [type1]
  sample_rate_Hz: 1000        # what the pipeline works at; a run card that says otherwise is rejected
  on_file_error: fail         # fail: stop, listing every unusable file; skip: quarantine it whole and go on
  physical_range:             # physical-unit logs (t_s,v_V,i_mA,laser_mm): rows outside are quarantined
    v_V: [-0.05, 30.0]        # a unipolar source: small negative values are noise around 0
    i_mA: [-0.5, 300.0]
    laser_mm: [-1.0, 11.0]    # the laser's 10 mm range, with margin

tracking:
  experiment: ingest

hydra:
  help:
    header: |-
      ingest: every raw log under data/raw/<wire>/ (CSV or Parquet, ADC counts or physical units, each with
      its run card) is validated and converted to data/interim/<wire>/<run_id>.parquet. Unusable rows go to
      data/interim/quarantine/ with their reason; counts to reports/ingest.json and MLflow.
