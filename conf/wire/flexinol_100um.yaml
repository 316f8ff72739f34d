# Held-out wire (never seen by the shared model's training): Dynalloy Flexinol LT 0.004" (100 um), 150 mm.
# Only what differs from the material (conf/material/flexinol.yaml) and from the seed's set-up is stated.
# Sources: [DS] Dynalloy "Technical characteristics of Flexinol actuator wires" (data sheet, table of
# diameters): 0.004" = 0.100 mm, resistance 3.0 ohm/inch (118 ohm/m), pull force 143 g, approx. current
# for 1 s contraction 200 mA, cooling time 1.1 s (LT, 70 C alloy).
# The data sheet's ohm/m is cited, not used: R comes from the material's resistivity and the geometry
# (~7 % above rho/A when cold: martensite, stretched); docs/simulator_card_held_out_wires.md, "Resistance".
# [CC] Churchill-Chu natural convection of a horizontal cylinder (Incropera, eq. 9.34), as for type2/type3.
# Thicker Flexinol (0.006" = 410 mA, 0.010" = 1050 mA, 0.012" = 1500 mA) needs more than the seed rig's
# 200 mA current source (conf/rig/stm32h743.yaml), so 0.004" is the thickest wire this rig can drive.
defaults:
  - /material@material: flexinol
  - _self_
name: flexinol_100um
description: "Flexinol LT 100 um, 150 mm, As 70 C (held-out, Dynalloy data sheet)"
material:
  transformation_strain: 0.0290         # trained Flexinol actuator wire, as type1/type2
geometry:
  diameter_um: 100                      # [DS] 0.004"
  length_austenite_mm: 150             # actuator design (Flexinol is sold by length)
spring:
  stiffness_N_per_mm: 0.289             # 40 MPa * 2 * A / 2.18 mm stroke, as type2/type3
  initial_wire_stress_MPa: 180          # [DS] pull force 143 g on 7.85e-9 m^2 = 179 MPa
thermal:
  convection_W_per_m2K: 100             # [CC] type1's 180 * 148/267 (100 vs 50 um): tau = 1.35 s ([DS] cooling 1.1 s)
clamps:
  # Same set-up as the seed's wires (type1-3): both terminals of the U crimped in the fixed clamps near
  # ambient; the wire within a few fin lengths lambda = sqrt(k d / 4h) of each is cooler and transforms late.
  count: 2                              # seed section 2.2: the U shape puts both terminals on the fixed end
  zone_decay_lengths: 3.0               # segments cover 3 lambda (95 % of the excess temperature); beyond: bulk
  segments: 3                           # clamp-zone resolution (numerical choice, as type1-3)
  elements_per_segment: 16              # coarser than the bulk: the clamp gradient smears each segment anyway
limits:
  current_max_mA: 182                   # [DS] 200 mA is for a 1 s contraction; steady state at 200 mA: 172 C
  max_temperature_C: 150                # Flexinol LT: stays below its training limit, as type2/type3
characterization:
  current_min_mA: 12                    # a small sensing current (R = v/i needs current), as type1-3's characterization
  current_max_mA: 182                   # [DS]-derived limit above (limits.current_max_mA)
  frequency_min_Hz: 0.02                # seed: characterization frequencies 20-200 mHz
  frequency_max_Hz: 0.2                 # seed: characterization frequencies 20-200 mHz