# The seed's characterization signal: current of random amplitude and random frequency (section 2.3).
# Levels and frequencies are drawn within the wire's `characterization` ranges.
_target_: smasense.rig.excitation.random_amplitude_frequency
_partial_: true
