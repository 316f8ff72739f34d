# Seed Table 1, NN7: inputs R, P; H1 16 simple sigmoid; one ReLU output.
name: nn07
inputs: [R_ohm, P_W]
h1:
  units: 16
  kind: simple
h2: null
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 7
  train_rmse_mm: 0.063
  val_rmse_mm: 0.068
  execution_time_ms: 0.2
