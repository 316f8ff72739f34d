# Paper scale (the default of `make run`): at least 20 min train, 5 min validation, 5 min test per wire.
name: full
simulate:
  train_s: 1200
  val_s: 300
  test_s: 300
train:
  windows_per_epoch: 100000
  max_epochs: 60
  patience: 6
  latency_calls: 2000
