# The feature pipeline (DESIGN section 5). Training, export (C streaming) and the closed loop read the same
# values from data/processed/<wire>/spec.json, so a model is always fed what it was trained on.
sample_rate_Hz: 1000
filter:                       # causal half-Gaussian, seed eqs. (4)-(5): weights exp(-i^2/(2 sigma^2)), i = 0..-(n-1)
  window_samples: 64          # |n| + 1 = 64 ms of history
  sigma_samples: 20.0         # ~16 ms group delay; noise of R down ~6x
window:                       # seed: "10 previous values with a 100 millisecond delay" (1 s of history)
  n_samples: 10
  lag_samples: 100
low_current:                  # R = v/i is undefined near 0 mA
  threshold_mA: 2.0
  policy: hold                # hold: keep the last R above threshold (as the embedded C); mask: R = NaN
