# @package _global_
# One training, validation and test batch, nothing written but metrics.json: python train.py debug=fdr
trainer:
  fast_dev_run: true
logger: null
callbacks:
  progress: null
