# Seed 001: a sine of period 15 s (1/15 Hz), scaled to the wire's stroke.
target: {_target_: smasense.rig.excitation.sine, _partial_: true, frequency_Hz: 0.06666666666666667}
levels_fraction_of_stroke: {mean: 0.45, amplitude: 0.3}
duration_s: 15
