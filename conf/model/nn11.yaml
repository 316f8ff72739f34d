# Seed Table 1, NN11: inputs R, P; H1 16 recurrent sigmoid; H2 8 recurrent ReLU; one ReLU output.
name: nn11
inputs: [R_ohm, P_W]
h1:
  units: 16
  kind: recurrent
h2:
  units: 8
  kind: recurrent
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 11
  train_rmse_mm: 0.023
  val_rmse_mm: 0.024
  execution_time_ms: 1.28
