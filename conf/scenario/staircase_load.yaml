# Seed 003: a set-point staircase, with a load disturbance (bias-spring preload +20 %) at 25 s.
target: {_target_: smasense.rig.excitation.staircase, _partial_: true, step_s: 10.0}
levels_fraction_of_stroke: {levels: [0.2, 0.45, 0.7, 0.45]}
duration_s: 40
disturbance: {at_s: 25.0, preload_factor: 1.2}
