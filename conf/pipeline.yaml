# The pipeline's parameters: one tree for every stage, composed from the config groups below.
#
# Every stage config (conf/<stage>.yaml) includes this file, so `python pipelines/<stage>.py key=value` sees the
# same values as the pipeline. `dvc exp run` composes it, with any `-S key=value` Hydra overrides, into
# params.yaml (.dvc/config: hydra.enabled); each DVC stage reads its sections from there
# (paths.params_file=params.yaml) and dvc.yaml lists the sections each stage depends on.
#   dvc exp run -S train.lr=3e-3                       # the sweep and what follows it rerun
#   dvc exp run -S controllers.pi_feedforward.kp=30    # tune, aggregate, the closed loop and the report rerun
#   dvc exp run -S models.nn10.h1.units=24             # an architecture of Table 1 (models/: the sweep's)
#   dvc exp run -S profile=smoke                       # the whole pipeline in about a minute
defaults:
  - profile: full
  - rig: stm32h743
  - excitation: random_amplitude_frequency
  - features: default
  - wire@wires.type1: type1
  - wire@wires.type2: type2
  - wire@wires.type3: type3
  - wire@wires.flexinol_25um: flexinol_25um               # validation wires (calibrate: never in shared training)
  - wire@wires.flexinol_100um: flexinol_100um
  - wire@wires.flexinol_50um_300mm: flexinol_50um_300mm
  - wire@wires.flexinol_25um_150mm: flexinol_25um_150mm   # blind-test wires (calibrate: never in shared training)
  - wire@wires.flexinol_50um_100mm: flexinol_50um_100mm
  - wire@wires.flexinol_38um_200mm: flexinol_38um_200mm   # more training wires of the shared model (calibrate)
  - wire@wires.flexinol_76um_150mm: flexinol_76um_150mm
  - wire@wires.flexinol_76um_300mm: flexinol_76um_300mm
  - wire@wires.flexinol_76um_400mm: flexinol_76um_400mm
  - wire@wires.flexinol_100um_100mm: flexinol_100um_100mm
  - wire@wires.flexinol_100um_250mm: flexinol_100um_250mm
  - wire@specimen: flexinol_specimen   # the measured isobaric specimen (calibration figure)
  - controller@controllers.pi_feedforward: pi_feedforward
  - controller@controllers.sliding_mode_nn: sliding_mode_nn
  - controller@controllers.nn_direct_online: nn_direct_online
  - controller@controllers.preisach_mrac: preisach_mrac
  - model@models.nn01: nn01
  - model@models.nn02: nn02
  - model@models.nn03: nn03
  - model@models.nn04: nn04
  - model@models.nn05: nn05
  - model@models.nn06: nn06
  - model@models.nn07: nn07
  - model@models.nn08: nn08
  - model@models.nn09: nn09
  - model@models.nn10: nn10
  - model@models.nn11: nn11
  - model@models.nn_ff: nn_ff
  - scenario@scenarios.paper_multisine: paper_multisine
  - scenario@scenarios.sine_15s: sine_15s
  - scenario@scenarios.sine_30s: sine_30s
  - scenario@scenarios.sine_60s: sine_60s
  - scenario@scenarios.sine_120s: sine_120s
  - scenario@scenarios.staircase_load: staircase_load
  - scenario@scenarios.step: step
  - scenario@scenarios.ambient_18C: ambient_18C
  - scenario@scenarios.ambient_28C: ambient_28C
  - scenario@scenarios.noise_x2: noise_x2
  - scenario@scenarios.preload_120: preload_120
  - scenario@scenarios.tune_multisine: tune_multisine
  - _self_

# simulate: the rig writes raw logs for every wire in simulate.wires
simulate:
  wires: ${profile.simulate.wires}      # which of `wires` to simulate (full: also the shared model's extra wires)
  seed: 20240601                        # base seed: each (wire, split) gets its own stream from it
  splits:                               # characterization runs per wire and their lengths (profile)
    train_s: ${profile.simulate.train_s}
    val_s: ${profile.simulate.val_s}
    test_s: ${profile.simulate.test_s}
  figures: true                         # loops, time series and isobaric figures (to reports/figures/simulate)
  isobaric_stresses_MPa: [50, 100, 150, 200]
  n_jobs: 2                             # runs in parallel, one core each (the same files: each run its own seeded streams)

# ingest: raw rig logs (simulated or real) to validated physical units
ingest:
  wires: null                 # null: every folder under data/raw/; or a list, e.g. [type1]
  sample_rate_Hz: 1000        # what the pipeline works at; a run card that says otherwise is rejected
  on_file_error: fail         # fail: stop, listing every unusable file; skip: quarantine it whole and go on
  physical_range:             # physical-unit logs (t_s,v_V,i_mA,laser_mm): rows outside are quarantined
    v_V: [-0.05, 30.0]        # a unipolar source: small negative values are noise around 0
    i_mA: [-0.5, 300.0]
    laser_mm: [-1.0, 11.0]    # the laser's 10 mm range, with margin

# preprocess: filtered R, P and D, windows, splits, normalization (the values: features)
preprocess:
  wires: null                 # null: every wire under data/interim/
  n_jobs: 2                   # wires in parallel, one core each (the same files: each wire is independent)

# train (the sweep stage): Adam and early stopping, for every network of Table 1
train:
  seed: 0
  optimizer:                  # adam (minibatches: lr, betas, batch_size, lr_schedule, windows_per_epoch) or lbfgs
    kind: adam
    # simple H1 (NN01-NN09): Adam stopped them at the linear baseline, full-batch L-BFGS reaches ~0.04 mm
    # (scripts/diagnose_fit.py), and a full batch of single samples is cheap; recurrent and flat: Adam
    by_h1_kind: {simple: lbfgs}
    stride: 24                # lbfgs: every 24th training window (50 k at profile full), full batch
    iterations_per_epoch: 25  # lbfgs: iterations between two validations (an "epoch" for early stopping)
    history_size: 50          # lbfgs: curvature pairs kept
    # starts per network, by optimizer (the lowest validation loss kept; nets/train.py initializations): full-batch
    # L-BFGS goes where its start leads, and a start can stop near the linear baseline; which one depends on the
    # CPU's floating-point rounding (NN08's seed 0 did on one machine, not on another). Table 1 shows every
    # network's spread over its starts. Adam: its minibatch draws; one start.
    inits_by_kind: {lbfgs: '${profile.train.lbfgs_inits}', adam: 1}
  lr: 2.0e-3                  # seed: Adam, alpha 0.001 at batch 256; x sqrt(4) for the 4x batch (bench_training.py)
  betas: [0.9, 0.999]         # seed: beta1 0.9, beta2 0.999
  batch_size: 1024            # 4x the former 256: a step costs little more, the epoch 3-4x less
  # constant (or plateau: the rate x factor after `patience` epochs without a lower validation loss). Constant, with
  # the profile's early-stopping patience 40: the validation loss of NN10 swings +-15 % from epoch to epoch, so the
  # plateau rule halved the rate too early and patience 12 stopped mid-plateau while the training loss still fell
  # (type 1, val / test mm: plateau + patience 12 0.0274 / 0.048, 24 CPU s; constant + 12 0.0214 / 0.038, 40 s;
  # constant + 40 0.0173 / 0.037 and 0.0171 / 0.033 on seeds 0 and 1, 69-87 s; NN05 0.0683 -> 0.0453 mm;
  # docs/measurements/training_convergence). Every trainer over `train` takes it: the sweep, crosswire's per-wire and
  # few-shot fits, calibrate's per-wire references, aggregate's retraining (calibrate's pooled and scratch: their own)
  lr_schedule:
    kind: constant
    factor: 0.5
    patience: 5               # plateau only: < the early-stopping patience, the rate halved before training gives up
  windows_per_epoch: ${profile.train.windows_per_epoch}   # a fresh random draw of training windows per epoch
  max_epochs: ${profile.train.max_epochs}
  patience: ${profile.train.patience}                     # early stopping on the validation loss
  min_improvement: 1.0e-3     # relative: smaller gains in validation loss (0.05 % in RMSE) do not count as progress
  val_stride: 10              # validate on every 10th window (neighbours are nearly identical)
  eval_batch_size: 8192
  num_threads: 1              # per job: the joblib launcher runs one job per core
  latency_calls: ${profile.train.latency_calls}
  progress_bar: true

# baselines: the trivial predictors every trained model is scored beside (src/smasense/nets/baselines.py):
# the training-mean constant and a linear least-squares fit on the window's inputs, on the same splits
baselines:
  # "Clearly beats": a model's RMSE must be at most (1 - min_improvement) x the better baseline's on judge_split.
  # 0.2: a network of hundreds of parameters that is within 20 % of a 21-coefficient linear fit has learned
  # nothing worth its cost; the margin also covers the split-to-split spread of the RMSE estimates.
  min_improvement: 0.2
  judge_split: val            # the split models are selected on; test stays untouched by every choice
  # (calibrate's learning curves are judged on test, where they are scored: their fits choose on neither)
  # the models used downstream (registered, run by the closed loop): a failed fit stops the stage. Every sweep model
  # is exported and profiled for Table 1's cost columns, failed fits too (table1.md marks them); none is used after
  required: ${profile.baselines.required}
  # The controllers' inverse models are scored where the controllers use them: held-out samples whose displacement
  # lies in the targets' band, these fractions of the stroke (covers every conf/scenario/ level; a test checks it)
  inverse_band_fraction_of_stroke: [0.1, 0.85]

# crosswire: NN10 on the three wire types, transfer matrix, few-shot calibration
crosswire:
  wires: [type1, type2, type3]
  model: nn10
  reuse_trained: [type1]        # the sweep's NN10 for type 1 (trained with the same config)
  n_jobs: 2                     # trainings in parallel, one core each
  few_shot_source: type1
  few_shot_seconds: 60
  # which 60 s: first | most_motion | coverage | spread | covering (nets/crosswire.py). spread: 6 pieces of 10 s
  # evenly over the log: the one stretch of most_motion covered 66 % of type 3's operating states and failed between
  # them. Which 60 s decides much (scripts/crosswire_few_shot_diagnosis.py: 3 or 12 pieces, or covering, pass other
  # wires and fail these): a known limit of 60 s cut from a random log
  few_shot_slice: spread
  few_shot_train:               # both the fine-tuned and the from-scratch model: over the per-wire training's
    # config (`train`), so its stopping rules too (train.lr_schedule, max_epochs, patience): a constant rate and
    # patience 5 stopped type 3 at its noise (kept epoch 2-3) and type 2's scratch model at the 40-epoch cap
    windows_per_epoch: 20000
    batch_size: 256             # 60 s of data: small batches
    lr: 1.0e-3
    min_improvement: 0.0

# export: ONNX and C of every trained model, parity checks, Cortex-M7 profile
export:
  wires: null                 # null: every wire under models/
  models: null                # null: every trained model; or a list, e.g. [nn10]
  register: [nn10]            # registered in the MLflow model registry as smasense-<wire>-<model>
  n_jobs: 2                   # models checked and profiled in parallel, one core each (the same results)
  tolerance_mm:               # max |difference| on the test data
    # Export defects (a lost normalization, a transposed weight, a missing bias) move outputs by >= 0.01 mm.
    # Float32 evaluation-order differences grow with the weights' size: the L-BFGS-trained simple networks
    # (weights up to ~90, NN10's below 2) differ by up to 7e-5 (ONNX) and 1.8e-4 mm (C network) where NN10
    # differs by 1e-6; 1e-4 / 3e-4 mm stay 10-30x below the laser's 3 um resolution (were 1e-5 / 1e-4).
    onnx_vs_torch: 1.0e-4
    c_net_vs_onnxruntime: 3.0e-4
    c_stream_vs_python: 1.0e-3
  mcu:
    enabled: auto             # auto: profile when arm-none-eabi-gcc and unicorn are there; true: require them
    models: ${profile.export.mcu_models}   # null: all exported models
    emx: ${profile.export.emx}     # also compile the ONNX with emx-onnx-cgen at the same flags
    warmup_ticks: 1200        # streaming ticks before the counted one (the window must be full)

# table1: the reproduced Table 1
table1:
  wire: type1

# closedloop: controllers x feedback source x scenarios on the simulated rig
closedloop:
  main_wire: type1
  wires: [type1, type2, type3]
  controllers: [pi_feedforward, sliding_mode_nn, nn_direct_online, preisach_mrac]
  scenarios: ${profile.closedloop.scenarios}
  all_wire_controllers: [pi_feedforward]       # on every wire: the paper's controller ...
  all_wire_scenarios: [paper_multisine]        # ... on the paper's scenario
  feedback: [laser, self_sensing]
  estimator: nn10                              # models/exports/<wire>/nn10/c: the exported C streaming API
  estimator_source: aggregate                  # sweep: the Table 1 sweep's export (models/exports); aggregate: the
                                               # NN10 retrained on closed-loop data (aggregate_models_dir/exports),
                                               # measured better (reports/closed_loop.md)
  aggregate_models_dir: ${aggregate.models_dir}
  aggregate_wire: ${aggregate.wire}            # the one wire aggregate retrains: the others keep the sweep's NN10
  duration_scale: ${profile.closedloop.duration_scale}
  warmup_s: 2.0
  seed: 11
  n_jobs: 2                                    # runs in parallel, one core each (the same results)
  plot_scenarios: ${profile.closedloop.plot_scenarios}   # runs on these get a tracking figure (reports/figures/closedloop/)
  gain_sets: [seed, tuned]                        # seed: the papers' gains (conf/controller/); tuned: the tune stage's
  seed_gain_scenarios: [paper_multisine, step, staircase_load]   # with tuned gains too: where the seeds' run
  tuned_gains_file: models/tuned/gains.yaml     # relative to paths.root
  sensing:                                     # the sensing-current policy while the loop runs on self-sensing
    min_current_mA: 5.0                        # every controller's saturation floor: R = v/i stays defined
                                               # (the C front end holds R below 2 mA) at 0.4 K of self-heating
  monitor:                                     # plausibility of the self-sensing estimate (control/monitor.py)
    calibration_quantile: 0.999                # margins/tolerance hold this share of the validation samples
    filter_tau_s: 0.02                         # first-order filter of the monitor's R and P
    slow_filter_tau_s: 0.3                     # the second estimate's slow R and P (the wire's thermal lag)
    hysteresis_intervals: 0                    # > 0: the second estimate adds a Preisach plane of this many
                                               # intervals on the thermally filtered power; 25 measured worse in
                                               # the loop (false alarms), 0: R, P terms alone (control/monitor.py)
    tolerance_quantile: 0.999                  # the disagreement tolerance: this quantile of the second
                                               # estimate's validation error
    max_stale_s: 0.2                           # an estimate held (current below the sensing threshold) this long
    max_rate_mm_per_s: 50.0                    # faster than the actuator can move
    debounce_s: 0.005                          # R, P range and disagreement checks must fail this long to flag
    holdoff_s: 0.05                            # the fallback lasts this long after a flag
    fallback: feedforward                      # feedforward | second_estimate | none (none: a diagnostic);
                                               # second_estimate measured worse (the loop on it goes unstable)
  tracking_gap:                                # why laser tracking differs from the paper's: one change per
    controller: pi_feedforward                 # explanation, laser feedback (control/tracking_gap.py)
    scenario: paper_multisine
    variants:
      tuned_gains: {description: "gains tuned for this plant (tune stage)", gains: tuned}
      no_sensor_noise: {description: "ADC, front-end, laser and current-source noise off", scenario: {noise_factor: 0.0}}
      half_speed_target: {description: "the same target at half its speed", scenario: {time_stretch: 2.0}}

# aggregate: closed-loop data aggregation (control/aggregate.py): laser-feedback runs of every controller over
# training-only targets, ingested as training logs; NN10 retrained, exported and evaluated each round
aggregate:
  wire: type1
  model: nn10
  rounds: ${profile.aggregate.rounds}
  controllers: [pi_feedforward, sliding_mode_nn, nn_direct_online, preisach_mrac]
  runs_per_controller: 1
  run_s: ${profile.aggregate.run_s}
  n_jobs: 2                         # collection and evaluation runs in parallel, one core each (the same results)
  seed: 31337                       # the collection targets' own stream (disjoint from closedloop.seed and scenarios)
  target: {_target_: smasense.rig.excitation.multisine_with_holds, _partial_: true, segment_min_s: 2.0,
           segment_max_s: 8.0, hold_probability: 0.5}
  levels_fraction_of_stroke: {low: 0.0, high: 0.9}
  raw_dir: data/aggregate/raw       # under paths.root: the closed-loop raw logs (CSV + run card), split train
  models_dir: models/aggregate      # under paths.root: the last round's NN10 and its C export

# tune: the controllers' gains tuned for this plant (Optuna TPE, laser feedback) on a tuning scenario that no
# stage evaluates on; the seeds' gains stay in conf/controller/, the tuned ones go to closedloop.tuned_gains_file
tune:
  wire: type1
  scenario: tune_multisine
  feedback: self_sensing            # the trials' loop: self_sensing (the closed loop's C estimator and monitor,
                                    # gains the estimate can follow) or laser (control/tuning.py)
  controllers: [pi_feedforward, sliding_mode_nn, nn_direct_online, preisach_mrac]
  n_trials: ${profile.tune.n_trials}
  duration_scale: ${profile.closedloop.duration_scale}
  seed: 0
  n_jobs: 2                         # the controllers' studies in parallel, one core each (the same results)
  temperature_penalty_mm: 10.0      # added to the RMSE of a trial whose wire passes its temperature limit
  search_space:                     # per controller: parameter -> {low, high, log}; in conf/controller/ units
    pi_feedforward:
      kp: {low: 2.0, high: 300.0, log: true}
      ki: {low: 5.0, high: 3000.0, log: true}
      ka: {low: 0.5, high: 100.0, log: true}
    sliding_mode_nn:
      lam_per_s: {low: 0.5, high: 40.0, log: true}
      k_d: {low: 0.5, high: 100.0, log: true}
      rho_mA: {low: 0.1, high: 50.0, log: true}
      a_per_mm: {low: 0.05, high: 20.0, log: true}
      k_f: {low: 0.1, high: 20.0, log: true}
    nn_direct_online:
      eta: {low: 0.1, high: 40.0, log: true}
      eta_final: {low: 0.01, high: 10.0, log: true}
      error_scale_per_mm: {low: 0.5, high: 20.0, log: true}
    preisach_mrac:
      a_per_s: {low: 0.3, high: 10.0, log: true}
      am_per_s: {low: 0.5, high: 20.0, log: true}
      bm_per_s: {low: 0.5, high: 20.0, log: true}
      gamma: {low: 0.05, high: 50.0, log: true}

# report: reports/REPORT.md
report:
  wire: type1
  model: nn10

# calibrate: one shared self-sensing model for every wire; zero-/few-shot calibration (conf/calibrate.yaml)
calibrate:
  shared_wires: [type1, type2, type3]   # the shared model trains on these, each scored in the report ...
  # ... and on these, not scored (no reference, learning curve or export): they widen the training set to
  # 38-100 um and 100-400 mm, which holds flexinol_100um and flexinol_50um_300mm (flexinol_25um lies below it).
  # Chosen after seeing the 3-wire results on those two held-out wires (60 s few-shot / per-wire NN10 1.71 and
  # 1.84): their figures since are not blind; a wire no choice has looked at is the test of that.
  extra_training_wires: ${profile.calibrate.extra_training_wires}   # (smoke: none)
  # Held out of the shared model's training and normalization (checked), in two roles (the report judges each):
  # validation: design choices (the extra training wires, the patience, the few-shot method) were made after
  # seeing their results, so their figures are validation figures; blind: chosen and committed before any
  # calibrate run scored them (commit order), no design choice changed after their first full-profile result.
  validation_wires: [flexinol_25um, flexinol_100um, flexinol_50um_300mm]
  blind_wires: ${profile.calibrate.blind_wires}   # (smoke: none: the smoke profile simulates the six report wires)
  model: nn10                           # the architecture (models.<name>)
  normalization: R+P+D                  # R/R_cold, P/P_scale, D as strain (features/wire_normalization.py)
  reuse_shared: false                   # true: keep a shared model trained on the same wires (development)
  n_jobs: 2                             # per-wire trainings and learning curves in parallel, one core each
  score_stride: 10                      # learning curves score every 10th test window
  shared_train:                         # over the pooled wires; the rest as `train`
    # the pooled model keeps the schedule its settings were chosen with (patience 12 below, the validation wires)
    lr_schedule: {kind: plateau, factor: 0.5, patience: 5}
    windows_per_epoch: ${profile.calibrate.windows_per_epoch}
    max_epochs: ${profile.calibrate.max_epochs}
    patience: ${profile.calibrate.patience}
  curve_seconds: [15, 30, 60, 120]      # the learning curve's calibration lengths
  scratch_seconds: [60]                 # ... where the per-wire model from scratch on the same seconds is the reference
  scratch_train:                        # that model's training (as crosswire.few_shot_train: 60 s of data)
    windows_per_epoch: 20000
    batch_size: 256
    lr: 1.0e-3
    lr_schedule: {kind: constant}
    min_improvement: 0.0
    max_epochs: ${profile.calibrate.scratch_max_epochs}
    patience: 12                        # its own, with its 40-epoch guard (train's 40 would always reach the guard)
  export_seconds: 60                    # the calibrated export of every wire
  min_seconds: 10                       # less laser data is refused: one heating and one cooling take ~5 s
  min_strain_range_pct: 1.0             # a recording that moves the wire less never left the cold state
  recording:                            # the excitation to record for a few-shot calibration
    excitation:
      _target_: smasense.nets.calibrate.calibration_current
      _partial_: true
    frequency_min_Hz: null              # null: the wire's characterization band (the rates of its use);
    frequency_max_Hz: null              # faster-only transitions never reach the hot end (0.1-0.2 Hz: 1.7 of 3 % strain)
    seed: 20240917
  few_shot:                             # the per-wire constants fitted with the shared weights frozen
    # The output neuron in closed form: ridge towards the shared weights, its strength by blocked CV over
    # ridge_folds stretches of the recording ([]: none). Before it, `steps` of full-batch Adam on the input
    # affine map, H1's bias shift and the output's affine map (0: none): on 60 s that fit raised the test
    # error on 4 of 6 wires (scripts/few_shot_adaptation.py), so the closed form alone is the default.
    ridge_strengths: [1.0e-4, 1.0e-3, 1.0e-2, 1.0e-1, 1.0]
    ridge_folds: 5
    steps: 0
    lr: 0.02
    prior: 1.0e-4                       # pull towards the zero-shot constants (identity)
    max_windows: ${profile.calibrate.few_shot_max_windows}   # evenly subsampled (neighbours are nearly identical)
  compared_few_shot:                    # beside it in the learning curve, on the same recording: the former method
    label: gradient constants           # (Adam on the input/H1/output-affine constants, no closed-form output)
    few_shot:                           # over calibrate.few_shot
      steps: ${profile.calibrate.compared_few_shot_steps}
      ridge_strengths: []
  targets:                              # issue 16
    few_shot_seconds: 60
    few_shot_max_ratio: 1.5             # few-shot RMSE / per-wire NN10 (full data) on every wire
    zero_shot_max_pct_of_stroke: 3.0    # on the held-out wires
    cost_max_ratio: 1.2                 # instructions per inference / NN10's
