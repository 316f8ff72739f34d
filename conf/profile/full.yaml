# Paper scale (the default of `make run`): at least 20 min train, 5 min validation, 5 min test per wire.
name: full
simulate:
  wires: [type1, type2, type3, flexinol_25um, flexinol_100um, flexinol_50um_300mm,   # the report's wires ...
          flexinol_38um_200mm, flexinol_76um_150mm, flexinol_76um_300mm, flexinol_76um_400mm, flexinol_100um_100mm,
          flexinol_100um_250mm,   # ... and calibrate.extra_training_wires ...
          flexinol_25um_150mm, flexinol_50um_100mm]   # ... and calibrate.blind_wires
  train_s: 1200
  val_s: 300
  test_s: 300
train:
  windows_per_epoch: 100000
  max_epochs: 1000         # a guard, not the stop: every network stops early before it (table1 says how)
  patience: 40             # epochs of 98 steps at batch 1024 at a constant rate (train.lr_schedule: why 40, not 12)
  latency_calls: 2000
  lbfgs_inits: 5           # starts per L-BFGS network (train.optimizer.inits_by_kind: why)
baselines:
  # the models the pipeline exports and uses downstream (baselines in conf/pipeline.yaml; the controllers' inverse
  # models: control/inverse_scores.py). sliding_mode_nn_inverse: on D, the dead-band direction tag and the velocity
  # (control/inverse_features.py) it beats the linear fit on the same inputs (the figures: reports/closed_loop.md,
  # inverse models).
  # pi_feedforward_inverse: the feedforward in use; with feedforward: auto (conf/controller/pi_feedforward.yaml)
  # it is the seed's cubic only where the cubic beats the line, else the line itself (no fitted model to fail).
  # calibrated_export: the calibrate stage's per-wire exports (few-shot, beside the baselines on the same seconds)
  required: [nn10, pi_feedforward_inverse, preisach_mrac_inverse, sliding_mode_nn_inverse, calibrated_export]
calibrate:
  extra_training_wires: [flexinol_38um_200mm, flexinol_76um_150mm, flexinol_76um_300mm, flexinol_76um_400mm,
                         flexinol_100um_100mm, flexinol_100um_250mm]
  blind_wires: [flexinol_25um_150mm, flexinol_50um_100mm]   # calibrate.blind_wires (committed before scored)
  windows_per_epoch: 100000
  max_epochs: 300          # a guard: with 8 training wires the shared model stops early at ~100 epochs
  patience: 12             # with its plateau schedule (calibrate.shared_train; 6 stopped it at 60-80 epochs, 0.05-0.1
                           # higher few-shot ratios); train's was 12 too until it went to a constant rate and 40
  compared_few_shot_steps: 300
  few_shot_max_windows: 4000
  scratch_max_epochs: 40
closedloop:
  scenarios: [paper_multisine, sine_15s, sine_30s, sine_60s, sine_120s, staircase_load, step, ambient_18C, ambient_28C, noise_x2, preload_120]
  plot_scenarios: [paper_multisine, step, staircase_load]
  duration_scale: 1.0
  inverse_steps: 3000       # the sliding-mode controller's inverse network (control/controllers.py)
aggregate:
  rounds: 1
  run_s: 300
tune:
  n_trials: 40
export:
  mcu_models: null
  emx: true
