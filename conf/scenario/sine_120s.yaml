# Seed 001: a sine of period 120 s (1/120 Hz), scaled to the wire's stroke.
target: {_target_: smasense.rig.excitation.sine, _partial_: true, frequency_Hz: 0.008333333333333333}
levels_fraction_of_stroke: {mean: 0.45, amplitude: 0.3}
duration_s: 120
