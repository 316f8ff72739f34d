# Seed 004: a step of the set point; overshoot and settling time are reported.
target: {_target_: smasense.rig.excitation.step, _partial_: true, at_s: 2.0}
levels_fraction_of_stroke: {initial: 0.2, final: 0.65}
duration_s: 12
step_metrics: true
