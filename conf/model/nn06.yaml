# Seed Table 1, NN6: inputs R, P; H1 8 simple sigmoid; one ReLU output.
name: nn06
inputs: [R_ohm, P_W]
h1:
  units: 8
  kind: simple
h2: null
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 6
  train_rmse_mm: 0.065
  val_rmse_mm: 0.07
  execution_time_ms: 0.17
