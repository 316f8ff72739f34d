pi_feedforward:
  gains:
    kp: 98.74794905366421
    ki: 203.22820079479257
    ka: 50.06340129839922
  seed_gains:
    kp: 27.0
    ki: 108.0
    ka: 10.8
  feedback: self_sensing
  tuning_rmse_mm: 0.06686001731857928
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.07466637024239951
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
  tuning_estimate_rmse_mm: 0.052551268467677645
  seed_tuning_estimate_rmse_mm: 0.04383483877360964
  laser_tuning_rmse_mm: 0.04212569205152166
sliding_mode_nn:
  gains:
    lam_per_s: 8.490579350766662
    k_d: 14.649971111006177
    rho_mA: 0.5924518245676691
    a_per_mm: 0.061495101173768336
    k_f: 0.21887367352419865
  seed_gains:
    lam_per_s: 4.0
    k_d: 10.0
    rho_mA: 5.0
    a_per_mm: 0.5
    k_f: 5.0
  feedback: self_sensing
  tuning_rmse_mm: 0.05264199425027789
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.14326471746485187
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
  tuning_estimate_rmse_mm: 0.09702794154675966
  seed_tuning_estimate_rmse_mm: 0.07063902384053279
  laser_tuning_rmse_mm: 0.03863257188379359
nn_direct_online:
  gains:
    eta: 4.628971095403751
    eta_final: 0.07258291750617242
    error_scale_per_mm: 8.205266622399044
  seed_gains:
    eta: 4.0
    eta_final: 0.2
    error_scale_per_mm: 2.0
  feedback: self_sensing
  tuning_rmse_mm: 0.10833848712764838
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.12592318966475138
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
  tuning_estimate_rmse_mm: 0.10741435719283177
  seed_tuning_estimate_rmse_mm: 0.10302200074089451
  laser_tuning_rmse_mm: 0.05049939906807927
preisach_mrac:
  gains:
    a_per_s: 1.0603767191327695
    am_per_s: 17.042890952837194
    bm_per_s: 16.493361265777445
    gamma: 16.41579457399149
  seed_gains:
    a_per_s: 2.0
    am_per_s: 3.14
    bm_per_s: 3.14
    gamma: 2.0
  feedback: self_sensing
  tuning_rmse_mm: 0.10269456060102049
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.10458156765298471
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
  tuning_estimate_rmse_mm: 0.08136883379840472
  seed_tuning_estimate_rmse_mm: 0.05050846968407442
  laser_tuning_rmse_mm: 0.08659555509616265
