# Seed Table 1, NN5: inputs R; H1 16 recurrent sigmoid; H2 8 simple ReLU; one ReLU output.
name: nn05
inputs: [R_ohm]
h1:
  units: 16
  kind: recurrent
h2:
  units: 8
  kind: simple
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 5
  train_rmse_mm: 0.149
  val_rmse_mm: 0.153
  execution_time_ms: 0.86
