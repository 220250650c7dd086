checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch{epoch:03d}"
  monitor: val/median_deg
  mode: min
  # save_top_k: Lightning's default 1, the best on validation only (epochNNN.ckpt); where it is the
  # last step, last.ckpt is a hard link to it (one file). Not set here: the key is part of a run's settings
  save_last: false        # last.ckpt is last_checkpoint's: Lightning >= 2.6 writes save_last only beside a new best
  auto_insert_metric_name: false
  save_on_train_epoch_end: false   # after each validation, where its score is: not at the end of an epoch a restart reopens
last_checkpoint:          # checkpoints/last.ckpt after every validation, whatever its score: what a killed run resumes from
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: last
  monitor: null
  save_top_k: 1
  save_on_train_epoch_end: false   # after the validation (and the best checkpoint's record of it)
  enable_version_counter: false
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
