# Main seed, eqs. (7)-(9): i = sat(i_PI + i_ff), forward-Euler PI with anti-windup; feedforward i_ff(D) fitted
# to the characterization data. Gains of the seed's type-1 rig; for other wires scaled by
# (current range / 90 mA) / (stroke / 3.1 mm).
kp: 27.0        # mA/mm
ki: 108.0       # mA/(mm s)
ka: 10.8        # 1/s, anti-windup
reference: {current_max_mA: 90.0, stroke_mm: 3.1}
# The feedforward (control/inverse_scores.py choose_feedforward): cubic = the seed's eq. (8), a cubic through the
# average of the heating and cooling branches; linear = the least-squares line on the tracked band (the linear
# baseline itself); auto = the cubic where it clearly beats its baselines on baselines.judge_split, else the line
# (reports/closed_loop.md shows both). A failed cubic in use is a failed fit (baselines.required).
feedforward: auto
