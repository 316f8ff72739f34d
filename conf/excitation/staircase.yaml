# Levels held `step_s` each, cycling (seed 003's set-point staircase).
_target_: smasense.rig.excitation.staircase
_partial_: true
levels: [0.5, 1.0, 1.5, 2.0, 2.5]
step_s: 10.0
