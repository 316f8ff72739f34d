# Seed Table 1, NN2: inputs R; H1 16 simple sigmoid; one ReLU output.
name: nn02
inputs: [R_ohm]
h1:
  units: 16
  kind: simple
h2: null
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 2
  train_rmse_mm: 0.168
  val_rmse_mm: 0.169
  execution_time_ms: 0.16
