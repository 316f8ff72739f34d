# Seconds, not minutes: the whole pipeline in about a minute, for tests.
name: smoke
simulate:
  train_s: 30
  val_s: 10
  test_s: 10
train:
  windows_per_epoch: 2048
  max_epochs: 2
  patience: 1
  latency_calls: 50
