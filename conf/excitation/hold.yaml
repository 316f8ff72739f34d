# A constant level.
_target_: smasense.rig.excitation.hold
_partial_: true
level: 1.5
