# Seed Table 1, NN3: inputs R; H1 16 simple sigmoid; H2 8 simple ReLU; one ReLU output.
name: nn03
inputs: [R_ohm]
h1:
  units: 16
  kind: simple
h2:
  units: 8
  kind: simple
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 3
  train_rmse_mm: 0.166
  val_rmse_mm: 0.168
  execution_time_ms: 0.19
