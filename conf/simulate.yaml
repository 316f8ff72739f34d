# `python pipelines/simulate.py` -- the simulated rig writes raw logs for every wire in `simulate.wires`.
defaults:
  - paths: default
  - rig: stm32h743
  - excitation: random_amplitude_frequency
  - profile: full
  - tracking: mlflow
  - wire@wires.type1: type1
  - wire@wires.type2: type2
  - wire@wires.type3: type3
  - wire@specimen: flexinol_specimen   # the measured isobaric specimen (calibration figure)
  - override hydra/help: smasense
  - _self_

simulate:
  wires: [type1, type2, type3]          # which of `wires` to simulate
  seed: 20240601                        # base seed: each (wire, split) gets its own stream from it
  splits:                               # characterization runs per wire and their lengths (profile)
    train_s: ${profile.simulate.train_s}
    val_s: ${profile.simulate.val_s}
    test_s: ${profile.simulate.test_s}
  figures: true                         # loops, time series and isobaric figures (to reports/figures/simulate)
  isobaric_stresses_MPa: [50, 100, 150, 200]

tracking:
  experiment: simulate

hydra:
  help:
    header: |-
      simulate: the simulated SMA rig. For every wire in simulate.wires, independent train, validation and
      test characterization runs (the seed's random-amplitude, random-frequency current) written as raw
      logs to data/raw/<wire>/ (CSV of ADC counts + run card), with figures and an MLflow run.
