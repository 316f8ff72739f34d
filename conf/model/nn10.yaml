# Seed Table 1, NN10: inputs R, P; H1 16 recurrent sigmoid; H2 8 simple ReLU; one ReLU output.
name: nn10
inputs: [R_ohm, P_W]
h1:
  units: 16
  kind: recurrent
h2:
  units: 8
  kind: simple
paper:                       # the seed's measured figures (type 1 wire, STM32H743 at 200 MHz)
  table_row: 10
  train_rmse_mm: 0.02
  val_rmse_mm: 0.019
  execution_time_ms: 0.94
