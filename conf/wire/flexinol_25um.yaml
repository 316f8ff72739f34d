# Held-out wire (never seen by the shared model's training): Dynalloy Flexinol LT 0.001" (25 um), 80 mm.
# Only what differs from the material (conf/material/flexinol.yaml) and from the seed's set-up is stated.
# Sources: [DS] Dynalloy "Technical characteristics of Flexinol actuator wires" (data sheet, table of
# diameters): 0.001" = 0.025 mm, resistance 36.2 ohm/inch (1425 ohm/m), pull force 7 g at the 172-190 MPa
# working stress, approx. current for 1 s contraction 45 mA, cooling time 0.18 s (LT, 70 C alloy).
# The data sheet's ohm/m is cited, not used: R comes from the material's resistivity and the geometry
# (~7 % above rho/A when cold: martensite, stretched); docs/simulator_card_held_out_wires.md, "Resistance".
# [CC] Churchill-Chu natural convection of a horizontal cylinder (Incropera, eq. 9.34), as for type2/type3.
defaults:
  - /material@material: flexinol
  - _self_
name: flexinol_25um
description: "Flexinol LT 25 um, 80 mm, As 70 C (held-out, Dynalloy data sheet)"
material:
  transformation_strain: 0.0290         # trained Flexinol actuator wire, as type1/type2
geometry:
  diameter_um: 25                       # [DS] 0.001"
  length_austenite_mm: 80              # actuator design (Flexinol is sold by length): a short actuator
spring:
  stiffness_N_per_mm: 0.034             # 40 MPa * 2 * A / 1.16 mm stroke, as type2/type3
  initial_wire_stress_MPa: 180          # [DS] pull force 7 g on 0.49e-9 m^2 = 140 MPa; the seed's 180 MPa as type1-3
thermal:
  convection_W_per_m2K: 333             # [CC] type1's 180 * 495/267 (25 vs 50 um): tau = 0.10 s ([DS] cooling 0.18 s)
clamps:
  # Same set-up as the seed's wires (type1-3): both terminals of the U crimped in the fixed clamps near
  # ambient; the wire within a few fin lengths lambda = sqrt(k d / 4h) of each is cooler and transforms late.
  count: 2                              # seed section 2.2: the U shape puts both terminals on the fixed end
  zone_decay_lengths: 3.0               # segments cover 3 lambda (95 % of the excess temperature); beyond: bulk
  segments: 3                           # clamp-zone resolution (numerical choice, as type1-3)
  elements_per_segment: 16              # coarser than the bulk: the clamp gradient smears each segment anyway
limits:
  current_max_mA: 40                    # [DS] 45 mA is for a 1 s contraction; steady state at 45 mA: 168 C
  max_temperature_C: 150                # Flexinol LT: stays below its training limit, as type2/type3
characterization:
  current_min_mA: 3                     # a small sensing current (R = v/i needs current), as type1-3's characterization
  current_max_mA: 40                    # [DS]-derived limit above (limits.current_max_mA)
  frequency_min_Hz: 0.02                # seed: characterization frequencies 20-200 mHz
  frequency_max_Hz: 0.2                 # seed: characterization frequencies 20-200 mHz