# initial until at_s, then final (seed 004's step).
_target_: smasense.rig.excitation.step
_partial_: true
initial: 0.5
final: 2.0
at_s: 2.0
