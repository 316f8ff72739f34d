# Seconds, not minutes: the whole pipeline in about a minute, for tests.
name: smoke
simulate:
  train_s: 30
  val_s: 10
  test_s: 10
