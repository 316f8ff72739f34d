# Seed 004: inverse Preisach feedforward (discretized plane, N = 40 as in the seed, least squares on the
# characterization data) and model-reference adaptive control by the MIT rule. Nominal model b/(s+a) of the
# compensated wire, first-order reference model am/(s+am) at 0.5 Hz (3.14 rad/s, as the seed), perfect
# model-following initial parameters. a, b: our compensated wire is faster than the seed's (0.74 rad/s).
n_intervals: 40
a_per_s: 2.0
b_per_s: 2.0
am_per_s: 3.14
bm_per_s: 3.14
gamma: 2.0
reference: {current_max_mA: 90.0, stroke_mm: 3.1}
