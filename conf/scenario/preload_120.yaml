# Robustness: the paper's target with the bias-spring preload 20 % higher than in training.
target: {_target_: smasense.rig.excitation.multisine_with_holds, _partial_: true}
levels_fraction_of_stroke: {low: 0.15, high: 0.8}
duration_s: 30
preload_factor: 1.2
