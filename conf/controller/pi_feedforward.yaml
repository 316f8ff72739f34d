# Main seed, eqs. (7)-(9): i = sat(i_PI + i_ff), forward-Euler PI with anti-windup; cubic feedforward fitted
# to the characterization data's average current-displacement curve. Gains of the seed's type-1 rig; for other
# wires scaled by (current range / 90 mA) / (stroke / 3.1 mm).
kp: 27.0        # mA/mm
ki: 108.0       # mA/(mm s)
ka: 10.8        # 1/s, anti-windup
reference: {current_max_mA: 90.0, stroke_mm: 3.1}
