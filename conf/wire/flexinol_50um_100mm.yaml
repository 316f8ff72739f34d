# Blind-test wire of the shared model (calibrate.blind_wires): held out of its training and normalization like
# the validation wires, and, unlike them, chosen and committed before any calibrate run scored it, so no design
# choice has looked at its result. Dynalloy Flexinol LT 0.002" (50 um), the seed's type1 wire, in a short
# 100 mm actuator (type2/type3's length): a length change alone, shorter than any 50 um wire seen so far.
# Only what differs from the material (conf/material/flexinol.yaml) and from the seed's set-up is stated.
# Sources: [DS] Dynalloy "Technical characteristics of Flexinol actuator wires": 0.002" = 0.050 mm,
# 12.0 ohm/inch (472 ohm/m), pull force 36 g, 85 mA for a 1 s contraction, cooling time 0.4 s (LT).
# The data sheet's ohm/m is cited, not used: R comes from the material's resistivity and the geometry
# (~7 % above rho/A when cold: martensite, stretched); docs/simulator_card_held_out_wires.md, "Resistance".
# [SS] limits: the current whose steady state (WireParams.steady_state_temperature_C, full austenite) stays
# below Flexinol LT's 150 C training limit, as flexinol_50um_300mm; the sensing floor as type1.
defaults:
  - /material@material: flexinol
  - _self_
name: flexinol_50um_100mm
description: "Flexinol LT 50 um, 100 mm, As 70 C (blind-test wire, Dynalloy data sheet)"
material:
  transformation_strain: 0.0290         # trained Flexinol actuator wire, as type1/type2
geometry:
  diameter_um: 50                       # [DS] 0.002"
  length_austenite_mm: 100              # actuator design: type2/type3's length
spring:
  stiffness_N_per_mm: 0.108             # 40 MPa * 2 * A / 1.45 mm stroke, as type2/type3
  initial_wire_stress_MPa: 180          # [DS] pull force 36 g on 1.96e-9 m^2 = 180 MPa
thermal:
  convection_W_per_m2K: 180             # type1's calibrated value (same diameter)
clamps:
  # Same set-up as the seed's wires (type1-3): both terminals of the U crimped in the fixed clamps near
  # ambient; the wire within a few fin lengths lambda = sqrt(k d / 4h) of each is cooler and transforms late.
  count: 2                              # seed section 2.2: the U shape puts both terminals on the fixed end
  zone_decay_lengths: 3.0               # segments cover 3 lambda (95 % of the excess temperature); beyond: bulk
  segments: 3                           # clamp-zone resolution (numerical choice, as type1-3)
  elements_per_segment: 16              # coarser than the bulk: the clamp gradient smears each segment anyway
limits:
  current_max_mA: 80                    # [SS] steady state at this current: 145 C, as flexinol_50um_300mm ([DS] 85 mA: 1 s contraction)
  max_temperature_C: 150                # Flexinol LT: stays below its training limit, as type2/type3
characterization:
  current_min_mA: 5                     # [SS] a small sensing current (R = v/i needs current), as type1
  current_max_mA: 80                    # = limits.current_max_mA
  frequency_min_Hz: 0.02                # seed: characterization frequencies 20-200 mHz
  frequency_max_Hz: 0.2                 # seed: characterization frequencies 20-200 mHz
