# Training wire of the shared model (calibrate.shared_wires), never a held-out one: Dynalloy Flexinol LT
# 0.004" (100 um), 100 mm: the thickest Flexinol this rig drives (see
# flexinol_100um), shorter than the held-out 100 um wire.
# Only what differs from the material (conf/material/flexinol.yaml) and from the seed's set-up is stated.
# Sources: [DS] Dynalloy "Technical characteristics of Flexinol actuator wires" (data sheet, table of
# diameters): 0.004" = 0.100 mm, resistance 3.0 ohm/inch (118 ohm/m), pull force 143 g, approx. current
# for 1 s contraction 200 mA, cooling time 1.1 s (LT, 70 C alloy).
# [CC] Churchill-Chu natural convection of a horizontal cylinder (Incropera, eq. 9.34), as for type2/type3.
# [SS] limits: the current whose steady state (WireParams.steady_state_temperature_C, full austenite) stays
# below Flexinol LT's 150 C training limit, as flexinol_100um; the sensing floor about 6.5 % of it, as type1-3.
defaults:
  - /material@material: flexinol
  - _self_
name: flexinol_100um_100mm
description: "Flexinol LT 100 um, 100 mm, As 70 C (shared-model training wire, Dynalloy data sheet)"
material:
  transformation_strain: 0.0290         # trained Flexinol actuator wire, as type1/type2
geometry:
  diameter_um: 100                      # [DS] 0.004"
  length_austenite_mm: 100              # actuator design (Flexinol is sold by length)
spring:
  stiffness_N_per_mm: 0.432             # 40 MPa * 2 * A / 1.45 mm stroke, as type2/type3
  initial_wire_stress_MPa: 180          # [DS] pull force 143 g on 7.85e-9 m^2 = 179 MPa
thermal:
  convection_W_per_m2K: 100             # [CC] type1's 180 * 148/267 (100 vs 50 um), as flexinol_100um: tau = 1.35 s ([DS] cooling 1.1 s)
clamps:
  # Same set-up as the seed's wires (type1-3): both terminals of the U crimped in the fixed clamps near
  # ambient; the wire within a few fin lengths lambda = sqrt(k d / 4h) of each is cooler and transforms late.
  count: 2                              # seed section 2.2: the U shape puts both terminals on the fixed end
  zone_decay_lengths: 3.0               # segments cover 3 lambda (95 % of the excess temperature); beyond: bulk
  segments: 3                           # clamp-zone resolution (numerical choice, as type1-3)
  elements_per_segment: 16              # coarser than the bulk: the clamp gradient smears each segment anyway
limits:
  current_max_mA: 182                   # [SS] steady state at this current: 146 C
  max_temperature_C: 150                # Flexinol LT: stays below its training limit, as type2/type3
characterization:
  current_min_mA: 12                    # [SS] a small sensing current (R = v/i needs current), as type1-3's characterization
  current_max_mA: 182                   # = limits.current_max_mA
  frequency_min_Hz: 0.02                # seed: characterization frequencies 20-200 mHz
  frequency_max_Hz: 0.2                 # seed: characterization frequencies 20-200 mHz
