# Seed 001: a sine of period 60 s (1/60 Hz), scaled to the wire's stroke.
target: {_target_: smasense.rig.excitation.sine, _partial_: true, frequency_Hz: 0.016666666666666666}
levels_fraction_of_stroke: {mean: 0.45, amplitude: 0.3}
duration_s: 60
