# lightning.Trainer on the CPU. The keys users set most are listed with Lightning's defaults, so
# that `trainer.fast_dev_run=true`, `trainer.max_steps=100` … work without a `+`.
_target_: lightning.Trainer
accelerator: cpu
devices: 1
max_epochs: 50
max_steps: -1
max_time: null
fast_dev_run: false
limit_train_batches: null
limit_val_batches: null
limit_test_batches: null
overfit_batches: 0.0
val_check_interval: null
check_val_every_n_epoch: 1
num_sanity_val_steps: 2
precision: 32-true
accumulate_grad_batches: 1
gradient_clip_val: null
log_every_n_steps: 10
enable_progress_bar: true
profiler: null
detect_anomaly: false
default_root_dir: ${paths.output_dir}
deterministic: false
