# @package _global_
# Overfit a few batches (the loss must go towards 0): python train.py debug=overfit
trainer:
  overfit_batches: 3
  max_epochs: 20
  num_sanity_val_steps: 0
logger: null
callbacks:
  checkpoint: null
  plots: null
