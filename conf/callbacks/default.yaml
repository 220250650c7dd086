checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch{epoch:03d}"
  monitor: val/median_deg
  mode: min
  save_last: true
  auto_insert_metric_name: false
lr_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: epoch
progress:
  _target_: lightning.pytorch.callbacks.RichProgressBar
plots:
  _target_: equipose.platform.callbacks.DistributionPlots
  out_dir: ${paths.output_dir}/plots
  num_images: 4
  level: 3
epoch_line:   # one line per epoch (loss, val median, time) when the output is not a terminal: `make demo > log`
  _target_: equipose.platform.callbacks.EpochProgressLine
  always: false
