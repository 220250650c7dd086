# @package _global_
# Lightning's simple profiler over one short epoch (report printed at the end)
trainer:
  max_epochs: 1
  limit_train_batches: 20
  limit_val_batches: 2
  limit_test_batches: 2
  profiler: simple
logger: null
