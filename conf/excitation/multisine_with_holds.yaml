# The main seed's closed-loop target: random multi-sine held at non-uniform intervals, within [low, high].
_target_: smasense.rig.excitation.multisine_with_holds
_partial_: true
low: 0.5
high: 2.5
n_components: 3
frequency_min_Hz: 0.02
frequency_max_Hz: 0.2
segment_min_s: 5.0
segment_max_s: 20.0
hold_probability: 0.35
