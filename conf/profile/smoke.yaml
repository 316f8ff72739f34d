# Seconds, not minutes: the whole pipeline in about a minute, for tests (60 s of training log: enough
# heating and cooling for the feedforward fit of the closed loop).
name: smoke
simulate:
  wires: [type1, type2, type3, flexinol_25um, flexinol_100um, flexinol_50um_300mm]   # the report's wires only
  train_s: 60
  val_s: 10
  test_s: 10
train:
  windows_per_epoch: 8192   # 8 steps of the full profile's batch (1024) per epoch
  max_epochs: 2
  patience: 1
  latency_calls: 50
  lbfgs_inits: 2           # two starts: the choice between them still runs, in seconds
baselines:
  required: []   # seconds of training cannot beat the baselines: failed fits are reported, not fatal
calibrate:
  extra_training_wires: []   # seconds of shared training: the report's three training wires are enough
  blind_wires: []            # the smoke profile simulates the report's six wires only
  windows_per_epoch: 2048
  max_epochs: 2
  patience: 1
  compared_few_shot_steps: 20
  few_shot_max_windows: 500
  scratch_max_epochs: 2
closedloop:
  scenarios: [paper_multisine, step]
  plot_scenarios: [paper_multisine]   # the figure REPORT.md shows; each costs ~0.3 s
  duration_scale: 0.15
  inverse_steps: 300
aggregate:
  rounds: 0      # round 0 only (evaluation, the model passed on): the retraining round is tested on its own
  run_s: 10
tune:
  n_trials: 3
export:
  mcu_models: [nn10]
  emx: false
