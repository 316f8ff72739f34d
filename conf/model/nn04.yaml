# Seed Table 1, NN4: inputs R; H1 32 simple sigmoid; H2 16 simple ReLU; one ReLU output.
name: nn04
inputs: [R_ohm]
h1:
  units: 32
  kind: simple
h2:
  units: 16
  kind: simple
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 4
  train_rmse_mm: 0.163
  val_rmse_mm: 0.175
  execution_time_ms: 0.29
