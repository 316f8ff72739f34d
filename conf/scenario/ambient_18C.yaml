# Robustness: the paper's target at 18 C ambient (the model was trained at 23 C).
target: {_target_: smasense.rig.excitation.multisine_with_holds, _partial_: true}
levels_fraction_of_stroke: {low: 0.15, high: 0.8}
duration_s: 30
ambient_C: 18
