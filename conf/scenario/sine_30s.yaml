# Seed 001: a sine of period 30 s (1/30 Hz), scaled to the wire's stroke.
target: {_target_: smasense.rig.excitation.sine, _partial_: true, frequency_Hz: 0.03333333333333333}
levels_fraction_of_stroke: {mean: 0.45, amplitude: 0.3}
duration_s: 30
