# @package _global_
# One training, validation and test batch: python train.py debug=fdr. Written: the run's record
# (metrics.json, predictions.csv, degree_fit.png, error_histograms.png), Hydra's .hydra/ and
# train.log and the folder's .lock — no checkpoint (as Lightning's fast_dev_run), no distribution
# plots, no logger run.
trainer:
  fast_dev_run: true
logger: null
callbacks:
  progress: null
  checkpoint: null
  last_checkpoint: null
  plots: null
  lr_monitor: null
