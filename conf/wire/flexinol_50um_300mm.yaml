# Held-out wire (never seen by the shared model's training): Dynalloy Flexinol LT 0.002" (50 um) as type1,
# but 300 mm long: a length change alone. Only what differs from the material and type1 is stated.
# Sources: [DS] Dynalloy "Technical characteristics of Flexinol actuator wires": 0.002" = 0.050 mm,
# 12.0 ohm/inch (472 ohm/m), pull force 36 g, 85 mA for a 1 s contraction, cooling time 0.4 s (LT).
# The data sheet's ohm/m is cited, not used: R comes from the material's resistivity and the geometry
# (~7 % above rho/A when cold: martensite, stretched); docs/simulator_card_held_out_wires.md, "Resistance".
defaults:
  - /material@material: flexinol
  - _self_
name: flexinol_50um_300mm
description: "Flexinol LT 50 um, 300 mm, As 70 C (held-out, Dynalloy data sheet)"
material:
  transformation_strain: 0.0290         # trained Flexinol actuator wire, as type1/type2
geometry:
  diameter_um: 50                       # [DS] 0.002"
  length_austenite_mm: 300             # actuator design: a longer actuator than the seed's 200 mm
spring:
  stiffness_N_per_mm: 0.036             # 40 MPa * 2 * A / 4.35 mm stroke, as type2/type3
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
  current_max_mA: 80                    # [DS] 85 mA is for a 1 s contraction; steady state at 80 mA: 145 C
  max_temperature_C: 150                # Flexinol LT: stays below its training limit, as type2/type3
characterization:
  current_min_mA: 5                     # a small sensing current (R = v/i needs current), as type1-3's characterization
  current_max_mA: 80                    # [DS]-derived limit above (limits.current_max_mA)
  frequency_min_Hz: 0.02                # seed: characterization frequencies 20-200 mHz
  frequency_max_Hz: 0.2                 # seed: characterization frequencies 20-200 mHz