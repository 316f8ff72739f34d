# mean + amplitude * sin(2 pi f t + phase); units follow the caller (mA for currents, mm for targets).
_target_: smasense.rig.excitation.sine
_partial_: true
mean: 1.5
amplitude: 1.0
frequency_Hz: 0.0667
