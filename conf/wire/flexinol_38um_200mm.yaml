# Training wire of the shared model (calibrate.shared_wires), never a held-out one: Dynalloy Flexinol LT
# 0.0015" (38 um), 200 mm: type2's diameter at type1's length.
# Only what differs from the material (conf/material/flexinol.yaml) and from the seed's set-up is stated.
# Sources: [DS] Dynalloy "Technical characteristics of Flexinol actuator wires" (data sheet, table of
# diameters): 0.0015" = 0.038 mm, resistance 21.0 ohm/inch (827 ohm/m), pull force 17 g, approx. current
# for 1 s contraction 55 mA, cooling time 0.25 s (LT, 70 C alloy).
# [CC] Churchill-Chu natural convection of a horizontal cylinder (Incropera, eq. 9.34), as for type2/type3.
# [SS] limits: the current whose steady state (WireParams.steady_state_temperature_C, full austenite) stays
# below Flexinol LT's 150 C training limit, as flexinol_100um; the sensing floor about 6.5 % of it, as type1-3.
defaults:
  - /material@material: flexinol
  - _self_
name: flexinol_38um_200mm
description: "Flexinol LT 38 um, 200 mm, As 70 C (shared-model training wire, Dynalloy data sheet)"
material:
  transformation_strain: 0.0290         # trained Flexinol actuator wire, as type1/type2
geometry:
  diameter_um: 38                       # [DS] 0.0015"
  length_austenite_mm: 200              # actuator design (Flexinol is sold by length)
spring:
  stiffness_N_per_mm: 0.0312            # 40 MPa * 2 * A / 2.91 mm stroke, as type2/type3
  initial_wire_stress_MPa: 180          # the seed's 180 MPa as type1-3 ([DS] pull force 17 g on 1.13e-9 m^2 = 147 MPa)
thermal:
  convection_W_per_m2K: 228             # [CC] as type2 (same diameter): type1's 180 * 335/264
clamps:
  # Same set-up as the seed's wires (type1-3): both terminals of the U crimped in the fixed clamps near
  # ambient; the wire within a few fin lengths lambda = sqrt(k d / 4h) of each is cooler and transforms late.
  count: 2                              # seed section 2.2: the U shape puts both terminals on the fixed end
  zone_decay_lengths: 3.0               # segments cover 3 lambda (95 % of the excess temperature); beyond: bulk
  segments: 3                           # clamp-zone resolution (numerical choice, as type1-3)
  elements_per_segment: 16              # coarser than the bulk: the clamp gradient smears each segment anyway
limits:
  current_max_mA: 62                    # [SS] as type2 (same diameter), steady state 138 C
  max_temperature_C: 150                # Flexinol LT: stays below its training limit, as type2/type3
characterization:
  current_min_mA: 4                     # [SS] a small sensing current (R = v/i needs current), as type1-3's characterization
  current_max_mA: 62                    # = limits.current_max_mA
  frequency_min_Hz: 0.02                # seed: characterization frequencies 20-200 mHz
  frequency_max_Hz: 0.2                 # seed: characterization frequencies 20-200 mHz
