# The pipeline (DESIGN section 2). Each stage is a thin Hydra entry point; its configs are deps.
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
      - conf/profile
      - data/reference/flexinol_isobaric
    params:
      - profile
    outs:
      - data/raw
      - reports/figures/simulate
    metrics:
      - reports/simulate.json:
          cache: false
