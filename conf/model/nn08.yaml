# Seed Table 1, NN8: inputs R, P; H1 16 simple sigmoid; H2 8 simple ReLU; one ReLU output.
name: nn08
inputs: [R_ohm, P_W]
h1:
  units: 16
  kind: simple
h2:
  units: 8
  kind: simple
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 8
  train_rmse_mm: 0.051
  val_rmse_mm: 0.058
  execution_time_ms: 0.23
