# Seed 001, eqs. (1)-(4): i = i_NN + i_f - k_D r - rho tanh(a r), r = de/dt + lambda e, i_f = k_f (T dy_d/dt + y_d).
# The inverse network: two tansig hidden layers (4, 5), inputs displacement, direction tag and (beyond the seed)
# velocity (control/inverse_features.py), trained on characterization data. The seed's gains are for a
# voltage-driven rig (V, mm); here converted to current with 20 mA per V (its 0-5 V drive against our 0-90 mA),
# then scaled per wire as the PI gains.
lam_per_s: 4.0
k_d: 10.0        # mA s/mm  (0.5 V s/mm)
rho_mA: 5.0      # (0.25 V)
a_per_mm: 0.5
k_f: 5.0         # mA/mm  (0.25 V/mm)
T_s: 0.5         # first-order time constant of the wire-spring response
hidden: [4, 5]
inverse_steps: ${profile.closedloop.inverse_steps}   # Adam steps of the inverse network's fit (annealed rate)
reference: {current_max_mA: 90.0, stroke_mm: 3.1}
