# An extra row beyond the seed's Table 1: feed-forward sigmoid neurons over the whole flattened window
# (10 samples x R, P), then ReLU neurons: window memory without recurrence, for comparison with NN8 and NN10.
name: nn_ff
inputs: [R_ohm, P_W]
h1:
  units: 16
  kind: flat
h2:
  units: 8
  kind: simple
paper: null
