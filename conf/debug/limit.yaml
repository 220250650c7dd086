# @package _global_
# A short real run: 3 epochs of 10 training batches, 2 validation and 2 test batches
trainer:
  max_epochs: 3
  limit_train_batches: 10
  limit_val_batches: 2
  limit_test_batches: 2
logger: null
