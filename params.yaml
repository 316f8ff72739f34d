profile:
  name: full
  simulate:
    wires:
    - type1
    - type2
    - type3
    - flexinol_25um
    - flexinol_100um
    - flexinol_50um_300mm
    - flexinol_38um_200mm
    - flexinol_76um_150mm
    - flexinol_76um_300mm
    - flexinol_76um_400mm
    - flexinol_100um_100mm
    - flexinol_100um_250mm
    - flexinol_25um_150mm
    - flexinol_50um_100mm
    train_s: 1200
    val_s: 300
    test_s: 300
  train:
    windows_per_epoch: 100000
    max_epochs: 1000
    patience: 40
    latency_calls: 2000
    lbfgs_inits: 5
  baselines:
    required:
    - nn10
    - pi_feedforward_inverse
    - preisach_mrac_inverse
    - sliding_mode_nn_inverse
    - calibrated_export
  calibrate:
    extra_training_wires:
    - flexinol_38um_200mm
    - flexinol_76um_150mm
    - flexinol_76um_300mm
    - flexinol_76um_400mm
    - flexinol_100um_100mm
    - flexinol_100um_250mm
    blind_wires:
    - flexinol_25um_150mm
    - flexinol_50um_100mm
    windows_per_epoch: 100000
    max_epochs: 300
    patience: 12
    compared_few_shot_steps: 300
    few_shot_max_windows: 4000
    scratch_max_epochs: 40
  closedloop:
    scenarios:
    - paper_multisine
    - sine_15s
    - sine_30s
    - sine_60s
    - sine_120s
    - staircase_load
    - step
    - ambient_18C
    - ambient_28C
    - noise_x2
    - preload_120
    plot_scenarios:
    - paper_multisine
    - step
    - staircase_load
    duration_scale: 1.0
    inverse_steps: 3000
  aggregate:
    rounds: 1
    run_s: 300
  tune:
    n_trials: 40
  export:
    mcu_models: null
    emx: true
rig:
  sample_rate_Hz: 1000
  adc:
    bits: 16
    reference_V: 3.0
    noise_rms_counts: 2.0
  channels:
    voltage:
      gain_V_per_V: 5.0
      offset_V: 0.0
      front_end_noise_rms_mV: 0.5
    current:
      gain_mA_per_V: 66.6667
      offset_mA: 0.0
      front_end_noise_rms_mA: 0.005
    laser:
      gain_mm_per_V: 3.33333
  laser:
    range_mm: 10.0
    resolution_um: 3.0
    noise_rms_um: 1.0
    zero_reading_mm: 2.0
  current_source:
    dac_bits: 12
    full_scale_mA: 200.0
    compliance_V: 24.0
    noise_rms_mA: 0.02
  ambient:
    temperature_C: 23.0
    drift_rms_K: 0.3
    drift_correlation_s: 600.0
  leads:
    resistance_ohm: 0.17
    tempco_per_K: 0.00393
excitation:
  _target_: smasense.rig.excitation.random_amplitude_frequency
  _partial_: true
features:
  sample_rate_Hz: 1000
  filter:
    window_samples: 64
    sigma_samples: 20.0
  window:
    n_samples: 10
    lag_samples: 100
  low_current:
    threshold_mA: 2.0
    policy: hold
wires:
  type1:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: type1
    description: Flexinol 50 um, 200 mm, As 70 C (seed type 1)
    geometry:
      diameter_um: 50
      length_austenite_mm: 200
    spring:
      stiffness_N_per_mm: 0.05
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 180
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 90
      max_temperature_C: 165
    characterization:
      current_min_mA: 5
      current_max_mA: 90
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  type2:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: type2
    description: Flexinol 38 um, 100 mm, As 70 C (seed type 2)
    geometry:
      diameter_um: 38
      length_austenite_mm: 100
    spring:
      stiffness_N_per_mm: 0.059
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 228
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 62
      max_temperature_C: 150
    characterization:
      current_min_mA: 4
      current_max_mA: 62
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  type3:
    material:
      name: saes_ht
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.033
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 80
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 86.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: type3
    description: SAES SmartFlex 76 um, 100 mm, As 90 C (seed type 3)
    geometry:
      diameter_um: 76
      length_austenite_mm: 100
    spring:
      stiffness_N_per_mm: 0.22
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 125
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 140
      max_temperature_C: 165
    characterization:
      current_min_mA: 8
      current_max_mA: 140
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_25um:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_25um
    description: Flexinol LT 25 um, 80 mm, As 70 C (held-out, Dynalloy data sheet)
    geometry:
      diameter_um: 25
      length_austenite_mm: 80
    spring:
      stiffness_N_per_mm: 0.034
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 333
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 40
      max_temperature_C: 150
    characterization:
      current_min_mA: 3
      current_max_mA: 40
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_100um:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_100um
    description: Flexinol LT 100 um, 150 mm, As 70 C (held-out, Dynalloy data sheet)
    geometry:
      diameter_um: 100
      length_austenite_mm: 150
    spring:
      stiffness_N_per_mm: 0.289
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 100
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 182
      max_temperature_C: 150
    characterization:
      current_min_mA: 12
      current_max_mA: 182
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_50um_300mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_50um_300mm
    description: Flexinol LT 50 um, 300 mm, As 70 C (held-out, Dynalloy data sheet)
    geometry:
      diameter_um: 50
      length_austenite_mm: 300
    spring:
      stiffness_N_per_mm: 0.036
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 180
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 80
      max_temperature_C: 150
    characterization:
      current_min_mA: 5
      current_max_mA: 80
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_25um_150mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_25um_150mm
    description: Flexinol LT 25 um, 150 mm, As 70 C (blind-test wire, Dynalloy data
      sheet)
    geometry:
      diameter_um: 25
      length_austenite_mm: 150
    spring:
      stiffness_N_per_mm: 0.018
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 333
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 40
      max_temperature_C: 150
    characterization:
      current_min_mA: 3
      current_max_mA: 40
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_50um_100mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_50um_100mm
    description: Flexinol LT 50 um, 100 mm, As 70 C (blind-test wire, Dynalloy data
      sheet)
    geometry:
      diameter_um: 50
      length_austenite_mm: 100
    spring:
      stiffness_N_per_mm: 0.108
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 180
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 80
      max_temperature_C: 150
    characterization:
      current_min_mA: 5
      current_max_mA: 80
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_38um_200mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_38um_200mm
    description: Flexinol LT 38 um, 200 mm, As 70 C (shared-model training wire, Dynalloy
      data sheet)
    geometry:
      diameter_um: 38
      length_austenite_mm: 200
    spring:
      stiffness_N_per_mm: 0.0312
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 228
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 62
      max_temperature_C: 150
    characterization:
      current_min_mA: 4
      current_max_mA: 62
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_76um_150mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_76um_150mm
    description: Flexinol LT 76 um, 150 mm, As 70 C (shared-model training wire, Dynalloy
      data sheet)
    geometry:
      diameter_um: 76
      length_austenite_mm: 150
    spring:
      stiffness_N_per_mm: 0.167
      initial_wire_stress_MPa: 173
    thermal:
      convection_W_per_m2K: 125
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 135
      max_temperature_C: 150
    characterization:
      current_min_mA: 9
      current_max_mA: 135
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_76um_300mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_76um_300mm
    description: Flexinol LT 76 um, 300 mm, As 70 C (shared-model training wire, Dynalloy
      data sheet)
    geometry:
      diameter_um: 76
      length_austenite_mm: 300
    spring:
      stiffness_N_per_mm: 0.0833
      initial_wire_stress_MPa: 173
    thermal:
      convection_W_per_m2K: 125
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 135
      max_temperature_C: 150
    characterization:
      current_min_mA: 9
      current_max_mA: 135
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_76um_400mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_76um_400mm
    description: Flexinol LT 76 um, 400 mm, As 70 C (shared-model training wire, Dynalloy
      data sheet)
    geometry:
      diameter_um: 76
      length_austenite_mm: 400
    spring:
      stiffness_N_per_mm: 0.0625
      initial_wire_stress_MPa: 173
    thermal:
      convection_W_per_m2K: 125
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 135
      max_temperature_C: 150
    characterization:
      current_min_mA: 9
      current_max_mA: 135
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_100um_100mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_100um_100mm
    description: Flexinol LT 100 um, 100 mm, As 70 C (shared-model training wire,
      Dynalloy data sheet)
    geometry:
      diameter_um: 100
      length_austenite_mm: 100
    spring:
      stiffness_N_per_mm: 0.432
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 100
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 182
      max_temperature_C: 150
    characterization:
      current_min_mA: 12
      current_max_mA: 182
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
  flexinol_100um_250mm:
    material:
      name: flexinol_lt
      density_kg_per_m3: 6450
      specific_heat_J_per_kgK: 837
      latent_heat_J_per_kg: 24200
      youngs_modulus_austenite_GPa: 70
      youngs_modulus_martensite_GPa: 30
      transformation_strain: 0.029
      thermal_expansion_per_K: 8.8e-06
      resistivity_austenite_ohm_m: 8.9e-07
      resistivity_martensite_ohm_m: 1.02e-06
      resistivity_tempco_austenite_per_K: 0.0002
      resistivity_tempco_martensite_per_K: 0.0003
      resistivity_reference_C: 20
      thermal_conductivity_W_per_mK: 18
      r_phase:
        temperature_C: 60
        clausius_clapeyron_MPa_per_K: 16
        width_K: 2.0
        resistivity_ohm_m: 1.11e-06
        resistivity_tempco_per_K: 0.0002
        strain: 0.003
        latent_heat_J_per_kg: 6000
      kinetics:
        equilibrium_temperature_C: 66.65
        clausius_clapeyron_MPa_per_K: 7.65
        spinodal_superheat_K: 9.7
        barrier_MJ_per_m3: 2.4
        activation_volume_m3: 5.0e-23
        attempt_time_s: 0.01
        n_elements: 256
        spread_lower_K: 7.91
        spread_lower_K_per_MPa: 0.0394
        spread_upper_K: 11.77
        spread_upper_K_per_MPa: -0.0113
    name: flexinol_100um_250mm
    description: Flexinol LT 100 um, 250 mm, As 70 C (shared-model training wire,
      Dynalloy data sheet)
    geometry:
      diameter_um: 100
      length_austenite_mm: 250
    spring:
      stiffness_N_per_mm: 0.173
      initial_wire_stress_MPa: 180
    thermal:
      convection_W_per_m2K: 100
    clamps:
      count: 2
      zone_decay_lengths: 3.0
      segments: 3
      elements_per_segment: 16
    limits:
      current_max_mA: 182
      max_temperature_C: 150
    characterization:
      current_min_mA: 12
      current_max_mA: 182
      frequency_min_Hz: 0.02
      frequency_max_Hz: 0.2
specimen:
  material:
    name: flexinol_lt
    density_kg_per_m3: 6450
    specific_heat_J_per_kgK: 837
    latent_heat_J_per_kg: 24200
    youngs_modulus_austenite_GPa: 70
    youngs_modulus_martensite_GPa: 30
    transformation_strain: 0.0411
    thermal_expansion_per_K: 8.8e-06
    resistivity_austenite_ohm_m: 8.9e-07
    resistivity_martensite_ohm_m: 1.02e-06
    resistivity_tempco_austenite_per_K: 0.0002
    resistivity_tempco_martensite_per_K: 0.0003
    resistivity_reference_C: 20
    thermal_conductivity_W_per_mK: 18
    r_phase:
      temperature_C: 60
      clausius_clapeyron_MPa_per_K: 16
      width_K: 2.0
      resistivity_ohm_m: 1.11e-06
      resistivity_tempco_per_K: 0.0002
      strain: 0.003
      latent_heat_J_per_kg: 6000
    kinetics:
      equilibrium_temperature_C: 66.65
      clausius_clapeyron_MPa_per_K: 7.65
      spinodal_superheat_K: 9.7
      barrier_MJ_per_m3: 2.4
      activation_volume_m3: 5.0e-23
      attempt_time_s: 0.01
      n_elements: 256
      spread_lower_K: 7.91
      spread_lower_K_per_MPa: 0.0394
      spread_upper_K: 11.77
      spread_upper_K_per_MPa: -0.0113
  name: flexinol_specimen
  description: Flexinol LT isobaric specimen (maestrolab/calibrating, measured)
  geometry:
    diameter_um: 50
    length_austenite_mm: 100
  spring:
    stiffness_N_per_mm: 0.0
    initial_wire_stress_MPa: 100
  thermal:
    convection_W_per_m2K: 180
  clamps:
    count: 2
    zone_decay_lengths: 3.0
    segments: 3
    elements_per_segment: 16
  limits:
    current_max_mA: 60
    max_temperature_C: 150
  characterization:
    current_min_mA: 5
    current_max_mA: 60
    frequency_min_Hz: 0.02
    frequency_max_Hz: 0.2
controllers:
  pi_feedforward:
    kp: 27.0
    ki: 108.0
    ka: 10.8
    reference:
      current_max_mA: 90.0
      stroke_mm: 3.1
    feedforward: auto
  sliding_mode_nn:
    lam_per_s: 4.0
    k_d: 10.0
    rho_mA: 5.0
    a_per_mm: 0.5
    k_f: 5.0
    T_s: 0.5
    hidden:
    - 4
    - 5
    inverse_steps: 3000
    reference:
      current_max_mA: 90.0
      stroke_mm: 3.1
  nn_direct_online:
    eta: 4.0
    eta_final: 0.2
    eta_decay_s: 30.0
    error_scale_per_mm: 2.0
    window_step_s: 0.05
    update_every: 10
    seed: 0
    reference:
      current_max_mA: 90.0
      stroke_mm: 3.1
  preisach_mrac:
    n_intervals: 40
    a_per_s: 2.0
    b_per_s: 2.0
    am_per_s: 3.14
    bm_per_s: 3.14
    gamma: 2.0
    reference:
      current_max_mA: 90.0
      stroke_mm: 3.1
models:
  nn01:
    name: nn01
    inputs:
    - R_ohm
    h1:
      units: 8
      kind: simple
    h2: null
    paper:
      table_row: 1
      train_rmse_mm: 0.167
      val_rmse_mm: 0.169
      execution_time_ms: 0.14
  nn02:
    name: nn02
    inputs:
    - R_ohm
    h1:
      units: 16
      kind: simple
    h2: null
    paper:
      table_row: 2
      train_rmse_mm: 0.168
      val_rmse_mm: 0.169
      execution_time_ms: 0.16
  nn03:
    name: nn03
    inputs:
    - R_ohm
    h1:
      units: 16
      kind: simple
    h2:
      units: 8
      kind: simple
    paper:
      table_row: 3
      train_rmse_mm: 0.166
      val_rmse_mm: 0.168
      execution_time_ms: 0.19
  nn04:
    name: nn04
    inputs:
    - R_ohm
    h1:
      units: 32
      kind: simple
    h2:
      units: 16
      kind: simple
    paper:
      table_row: 4
      train_rmse_mm: 0.163
      val_rmse_mm: 0.175
      execution_time_ms: 0.29
  nn05:
    name: nn05
    inputs:
    - R_ohm
    h1:
      units: 16
      kind: recurrent
    h2:
      units: 8
      kind: simple
    paper:
      table_row: 5
      train_rmse_mm: 0.149
      val_rmse_mm: 0.153
      execution_time_ms: 0.86
  nn06:
    name: nn06
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 8
      kind: simple
    h2: null
    paper:
      table_row: 6
      train_rmse_mm: 0.065
      val_rmse_mm: 0.07
      execution_time_ms: 0.17
  nn07:
    name: nn07
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 16
      kind: simple
    h2: null
    paper:
      table_row: 7
      train_rmse_mm: 0.063
      val_rmse_mm: 0.068
      execution_time_ms: 0.2
  nn08:
    name: nn08
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 16
      kind: simple
    h2:
      units: 8
      kind: simple
    paper:
      table_row: 8
      train_rmse_mm: 0.051
      val_rmse_mm: 0.058
      execution_time_ms: 0.23
  nn09:
    name: nn09
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 32
      kind: simple
    h2:
      units: 16
      kind: simple
    paper:
      table_row: 9
      train_rmse_mm: 0.047
      val_rmse_mm: 0.051
      execution_time_ms: 0.31
  nn10:
    name: nn10
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 16
      kind: recurrent
    h2:
      units: 8
      kind: simple
    paper:
      table_row: 10
      train_rmse_mm: 0.02
      val_rmse_mm: 0.019
      execution_time_ms: 0.94
  nn11:
    name: nn11
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 16
      kind: recurrent
    h2:
      units: 8
      kind: recurrent
    paper:
      table_row: 11
      train_rmse_mm: 0.023
      val_rmse_mm: 0.024
      execution_time_ms: 1.28
  nn_ff:
    name: nn_ff
    inputs:
    - R_ohm
    - P_W
    h1:
      units: 16
      kind: flat
    h2:
      units: 8
      kind: simple
    paper: null
scenarios:
  paper_multisine:
    target:
      _target_: smasense.rig.excitation.multisine_with_holds
      _partial_: true
    levels_fraction_of_stroke:
      low: 0.15
      high: 0.8
    duration_s: 60
  sine_15s:
    target:
      _target_: smasense.rig.excitation.sine
      _partial_: true
      frequency_Hz: 0.06666666666666667
    levels_fraction_of_stroke:
      mean: 0.45
      amplitude: 0.3
    duration_s: 15
  sine_30s:
    target:
      _target_: smasense.rig.excitation.sine
      _partial_: true
      frequency_Hz: 0.03333333333333333
    levels_fraction_of_stroke:
      mean: 0.45
      amplitude: 0.3
    duration_s: 30
  sine_60s:
    target:
      _target_: smasense.rig.excitation.sine
      _partial_: true
      frequency_Hz: 0.016666666666666666
    levels_fraction_of_stroke:
      mean: 0.45
      amplitude: 0.3
    duration_s: 60
  sine_120s:
    target:
      _target_: smasense.rig.excitation.sine
      _partial_: true
      frequency_Hz: 0.008333333333333333
    levels_fraction_of_stroke:
      mean: 0.45
      amplitude: 0.3
    duration_s: 120
  staircase_load:
    target:
      _target_: smasense.rig.excitation.staircase
      _partial_: true
      step_s: 10.0
    levels_fraction_of_stroke:
      levels:
      - 0.2
      - 0.45
      - 0.7
      - 0.45
    duration_s: 40
    disturbance:
      at_s: 25.0
      preload_factor: 1.2
  step:
    target:
      _target_: smasense.rig.excitation.step
      _partial_: true
      at_s: 2.0
    levels_fraction_of_stroke:
      initial: 0.2
      final: 0.65
    duration_s: 12
    step_metrics: true
  ambient_18C:
    target:
      _target_: smasense.rig.excitation.multisine_with_holds
      _partial_: true
    levels_fraction_of_stroke:
      low: 0.15
      high: 0.8
    duration_s: 30
    ambient_C: 18
  ambient_28C:
    target:
      _target_: smasense.rig.excitation.multisine_with_holds
      _partial_: true
    levels_fraction_of_stroke:
      low: 0.15
      high: 0.8
    duration_s: 30
    ambient_C: 28
  noise_x2:
    target:
      _target_: smasense.rig.excitation.multisine_with_holds
      _partial_: true
    levels_fraction_of_stroke:
      low: 0.15
      high: 0.8
    duration_s: 30
    noise_factor: 2.0
  preload_120:
    target:
      _target_: smasense.rig.excitation.multisine_with_holds
      _partial_: true
    levels_fraction_of_stroke:
      low: 0.15
      high: 0.8
    duration_s: 30
    preload_factor: 1.2
  tune_multisine:
    target:
      _target_: smasense.rig.excitation.multisine_with_holds
      _partial_: true
      segment_min_s: 3.0
      segment_max_s: 10.0
    levels_fraction_of_stroke:
      low: 0.1
      high: 0.85
    duration_s: 40
    seed: 9001
simulate:
  wires:
  - type1
  - type2
  - type3
  - flexinol_25um
  - flexinol_100um
  - flexinol_50um_300mm
  - flexinol_38um_200mm
  - flexinol_76um_150mm
  - flexinol_76um_300mm
  - flexinol_76um_400mm
  - flexinol_100um_100mm
  - flexinol_100um_250mm
  - flexinol_25um_150mm
  - flexinol_50um_100mm
  seed: 20240601
  splits:
    train_s: 1200
    val_s: 300
    test_s: 300
  figures: true
  isobaric_stresses_MPa:
  - 50
  - 100
  - 150
  - 200
  n_jobs: 2
ingest:
  wires: null
  sample_rate_Hz: 1000
  on_file_error: fail
  physical_range:
    v_V:
    - -0.05
    - 30.0
    i_mA:
    - -0.5
    - 300.0
    laser_mm:
    - -1.0
    - 11.0
preprocess:
  wires: null
  n_jobs: 2
train:
  seed: 0
  optimizer:
    kind: adam
    by_h1_kind:
      simple: lbfgs
    stride: 24
    iterations_per_epoch: 25
    history_size: 50
    inits_by_kind:
      lbfgs: 5
      adam: 1
  lr: 0.002
  betas:
  - 0.9
  - 0.999
  batch_size: 1024
  lr_schedule:
    kind: constant
    factor: 0.5
    patience: 5
  windows_per_epoch: 100000
  max_epochs: 1000
  patience: 40
  min_improvement: 0.001
  val_stride: 10
  eval_batch_size: 8192
  num_threads: 1
  latency_calls: 2000
  progress_bar: true
baselines:
  min_improvement: 0.2
  judge_split: val
  required:
  - nn10
  - pi_feedforward_inverse
  - preisach_mrac_inverse
  - sliding_mode_nn_inverse
  - calibrated_export
  inverse_band_fraction_of_stroke:
  - 0.1
  - 0.85
crosswire:
  wires:
  - type1
  - type2
  - type3
  model: nn10
  reuse_trained:
  - type1
  n_jobs: 2
  few_shot_source: type1
  few_shot_seconds: 60
  few_shot_slice: spread
  few_shot_train:
    windows_per_epoch: 20000
    batch_size: 256
    lr: 0.001
    min_improvement: 0.0
export:
  wires: null
  models: null
  register:
  - nn10
  n_jobs: 2
  tolerance_mm:
    onnx_vs_torch: 0.0001
    c_net_vs_onnxruntime: 0.0003
    c_stream_vs_python: 0.001
  mcu:
    enabled: auto
    models: null
    emx: true
    warmup_ticks: 1200
table1:
  wire: type1
closedloop:
  main_wire: type1
  wires:
  - type1
  - type2
  - type3
  controllers:
  - pi_feedforward
  - sliding_mode_nn
  - nn_direct_online
  - preisach_mrac
  scenarios:
  - paper_multisine
  - sine_15s
  - sine_30s
  - sine_60s
  - sine_120s
  - staircase_load
  - step
  - ambient_18C
  - ambient_28C
  - noise_x2
  - preload_120
  all_wire_controllers:
  - pi_feedforward
  all_wire_scenarios:
  - paper_multisine
  feedback:
  - laser
  - self_sensing
  estimator: nn10
  estimator_source: aggregate
  aggregate_models_dir: models/aggregate
  aggregate_wire: type1
  duration_scale: 1.0
  warmup_s: 2.0
  seed: 11
  n_jobs: 2
  plot_scenarios:
  - paper_multisine
  - step
  - staircase_load
  gain_sets:
  - seed
  - tuned
  seed_gain_scenarios:
  - paper_multisine
  - step
  - staircase_load
  tuned_gains_file: models/tuned/gains.yaml
  sensing:
    min_current_mA: 5.0
  monitor:
    calibration_quantile: 0.999
    filter_tau_s: 0.02
    slow_filter_tau_s: 0.3
    hysteresis_intervals: 0
    tolerance_quantile: 0.999
    max_stale_s: 0.2
    max_rate_mm_per_s: 50.0
    debounce_s: 0.005
    holdoff_s: 0.05
    fallback: feedforward
  tracking_gap:
    controller: pi_feedforward
    scenario: paper_multisine
    variants:
      tuned_gains:
        description: gains tuned for this plant (tune stage)
        gains: tuned
      no_sensor_noise:
        description: ADC, front-end, laser and current-source noise off
        scenario:
          noise_factor: 0.0
      half_speed_target:
        description: the same target at half its speed
        scenario:
          time_stretch: 2.0
aggregate:
  wire: type1
  model: nn10
  rounds: 1
  controllers:
  - pi_feedforward
  - sliding_mode_nn
  - nn_direct_online
  - preisach_mrac
  runs_per_controller: 1
  run_s: 300
  n_jobs: 2
  seed: 31337
  target:
    _target_: smasense.rig.excitation.multisine_with_holds
    _partial_: true
    segment_min_s: 2.0
    segment_max_s: 8.0
    hold_probability: 0.5
  levels_fraction_of_stroke:
    low: 0.0
    high: 0.9
  raw_dir: data/aggregate/raw
  models_dir: models/aggregate
tune:
  wire: type1
  scenario: tune_multisine
  feedback: self_sensing
  controllers:
  - pi_feedforward
  - sliding_mode_nn
  - nn_direct_online
  - preisach_mrac
  n_trials: 40
  duration_scale: 1.0
  seed: 0
  n_jobs: 2
  temperature_penalty_mm: 10.0
  search_space:
    pi_feedforward:
      kp:
        low: 2.0
        high: 300.0
        log: true
      ki:
        low: 5.0
        high: 3000.0
        log: true
      ka:
        low: 0.5
        high: 100.0
        log: true
    sliding_mode_nn:
      lam_per_s:
        low: 0.5
        high: 40.0
        log: true
      k_d:
        low: 0.5
        high: 100.0
        log: true
      rho_mA:
        low: 0.1
        high: 50.0
        log: true
      a_per_mm:
        low: 0.05
        high: 20.0
        log: true
      k_f:
        low: 0.1
        high: 20.0
        log: true
    nn_direct_online:
      eta:
        low: 0.1
        high: 40.0
        log: true
      eta_final:
        low: 0.01
        high: 10.0
        log: true
      error_scale_per_mm:
        low: 0.5
        high: 20.0
        log: true
    preisach_mrac:
      a_per_s:
        low: 0.3
        high: 10.0
        log: true
      am_per_s:
        low: 0.5
        high: 20.0
        log: true
      bm_per_s:
        low: 0.5
        high: 20.0
        log: true
      gamma:
        low: 0.05
        high: 50.0
        log: true
report:
  wire: type1
  model: nn10
calibrate:
  shared_wires:
  - type1
  - type2
  - type3
  extra_training_wires:
  - flexinol_38um_200mm
  - flexinol_76um_150mm
  - flexinol_76um_300mm
  - flexinol_76um_400mm
  - flexinol_100um_100mm
  - flexinol_100um_250mm
  validation_wires:
  - flexinol_25um
  - flexinol_100um
  - flexinol_50um_300mm
  blind_wires:
  - flexinol_25um_150mm
  - flexinol_50um_100mm
  model: nn10
  normalization: R+P+D
  reuse_shared: false
  n_jobs: 2
  score_stride: 10
  shared_train:
    lr_schedule:
      kind: plateau
      factor: 0.5
      patience: 5
    windows_per_epoch: 100000
    max_epochs: 300
    patience: 12
  curve_seconds:
  - 15
  - 30
  - 60
  - 120
  scratch_seconds:
  - 60
  scratch_train:
    windows_per_epoch: 20000
    batch_size: 256
    lr: 0.001
    lr_schedule:
      kind: constant
    min_improvement: 0.0
    max_epochs: 40
    patience: 12
  export_seconds: 60
  min_seconds: 10
  min_strain_range_pct: 1.0
  recording:
    excitation:
      _target_: smasense.nets.calibrate.calibration_current
      _partial_: true
    frequency_min_Hz: null
    frequency_max_Hz: null
    seed: 20240917
  few_shot:
    ridge_strengths:
    - 0.0001
    - 0.001
    - 0.01
    - 0.1
    - 1.0
    ridge_folds: 5
    steps: 0
    lr: 0.02
    prior: 0.0001
    max_windows: 4000
  compared_few_shot:
    label: gradient constants
    few_shot:
      steps: 300
      ridge_strengths: []
  targets:
    few_shot_seconds: 60
    few_shot_max_ratio: 1.5
    zero_shot_max_pct_of_stroke: 3.0
    cost_max_ratio: 1.2
