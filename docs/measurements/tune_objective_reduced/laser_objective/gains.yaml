pi_feedforward:
  gains:
    kp: 290.4421965297448
    ki: 1087.3969890653102
    ka: 1.8798984888761592
  seed_gains:
    kp: 27.0
    ki: 108.0
    ka: 10.8
  tuning_rmse_mm: 0.028131080508928062
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.05511259435599519
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
sliding_mode_nn:
  gains:
    lam_per_s: 38.094444163565605
    k_d: 26.334290180194607
    rho_mA: 0.5713601179168629
    a_per_mm: 5.6587716213343455
    k_f: 0.1727929970672951
  seed_gains:
    lam_per_s: 4.0
    k_d: 10.0
    rho_mA: 5.0
    a_per_mm: 0.5
    k_f: 5.0
  tuning_rmse_mm: 0.025258703754483466
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.13151300386558457
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
nn_direct_online:
  gains:
    eta: 6.684460392297764
    eta_final: 7.642923753808112
    error_scale_per_mm: 11.903920324236143
  seed_gains:
    eta: 4.0
    eta_final: 0.2
    error_scale_per_mm: 2.0
  tuning_rmse_mm: 0.046361117364667054
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.10969544407401291
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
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
  tuning_rmse_mm: 0.08659555509616265
  tuning_over_temperature: false
  seed_tuning_rmse_mm: 0.0908660156785456
  seed_tuning_over_temperature: false
  n_trials: 20
  scenario: tune_multisine
  wire: type1
