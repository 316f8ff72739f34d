# Seed Table 1, NN9: inputs R, P; H1 32 simple sigmoid; H2 16 simple ReLU; one ReLU output.
name: nn09
inputs: [R_ohm, P_W]
h1:
  units: 32
  kind: simple
h2:
  units: 16
  kind: simple
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 9
  train_rmse_mm: 0.047
  val_rmse_mm: 0.051
  execution_time_ms: 0.31
