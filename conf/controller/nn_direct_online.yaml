# Seed 003: direct neural control learning online, no pre-training: inputs e(t), e(t-T), e(t-2T), four sigmoid
# hidden neurons, a sigmoid output scaled to the current range; back-propagation with the sign of the plant
# Jacobian (+1); the learning rate decays from eta to eta_final (the seed lowers it "as the system responds").
eta: 4.0
eta_final: 0.2
eta_decay_s: 30.0
error_scale_per_mm: 2.0
window_step_s: 0.05
update_every: 10
seed: 0
reference: {current_max_mA: 90.0, stroke_mm: 3.1}
