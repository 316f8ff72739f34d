# Robustness: the paper's target with doubled sensor noise (ADC, voltage, current and laser).
target: {_target_: smasense.rig.excitation.multisine_with_holds, _partial_: true}
levels_fraction_of_stroke: {low: 0.15, high: 0.8}
duration_s: 30
noise_factor: 2.0
