# Seed Table 1, NN1: inputs R; H1 8 simple sigmoid; one ReLU output.
name: nn01
inputs: [R_ohm]
h1:
  units: 8
  kind: simple
h2: null
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 1
  train_rmse_mm: 0.167
  val_rmse_mm: 0.169
  execution_time_ms: 0.14
