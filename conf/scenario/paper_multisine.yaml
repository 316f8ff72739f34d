# Main seed, section 4: sines of random amplitude and frequency, held constant at non-uniform intervals.
target: {_target_: smasense.rig.excitation.multisine_with_holds, _partial_: true}
levels_fraction_of_stroke: {low: 0.15, high: 0.8}
duration_s: 60
