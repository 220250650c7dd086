# offline by default: runs/<...>/wandb, sync later with `wandb sync`
wandb:
  _target_: lightning.pytorch.loggers.WandbLogger
  project: equipose
  name: ${name}
  save_dir: ${paths.output_dir}
  offline: true
  log_model: false
