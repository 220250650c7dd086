_target_: lightning.Trainer
accelerator: cpu
devices: 1
max_epochs: 50
log_every_n_steps: 10
default_root_dir: ${paths.output_dir}
deterministic: false
