batch_size: 8
callbacks:
  checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    auto_insert_metric_name: false
    dirpath: <output_dir>/checkpoints
    filename: epoch{epoch:03d}
    mode: min
    monitor: val/median_deg
    save_last: false
    save_on_train_epoch_end: false
  epoch_line:
    _target_: equipose.platform.callbacks.EpochProgressLine
    always: false
  last_checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: <output_dir>/checkpoints
    enable_version_counter: false
    filename: last
    monitor: null
    save_on_train_epoch_end: false
    save_top_k: 1
  lr_monitor:
    _target_: lightning.pytorch.callbacks.LearningRateMonitor
    logging_interval: epoch
  plots:
    _target_: equipose.platform.callbacks.DistributionPlots
    level: 3
    num_images: 4
    out_dir: <output_dir>/plots
  progress:
    _target_: lightning.pytorch.callbacks.RichProgressBar
ckpt_path: null
dataset:
  class_names:
  - bathtub
  - bed
  - chair
  - desk
  - dresser
  - monitor
  - night_stand
  - sofa
  - table
  - toilet
  datamodule:
    _target_: equipose.platform.ModelNet10DataModule
    batch_size: 8
    channels: null
    image_size: 64
    in_memory: true
    label_frame: object_to_camera
    normalize: imagenet
    num_workers: 1
    render:
      image_size: 64
      models_per_class: 20
      models_version: 2
      seed: 0
      test_models_per_class: 3
      test_views: 20
      train_views: 50
    root: <data_dir>/modelnet10_synth_v2_64
    seed: 0
    val_fraction: 0.1
    views_per_model: null
  label_frame: object_to_camera
  loglik_level: null
  name: modelnet10_synth
image_size: 64
lmax: 6
logger:
  wandb:
    _target_: lightning.pytorch.loggers.WandbLogger
    log_model: false
    name: cpu_tier
    offline: true
    project: equipose
    save_dir: <output_dir>
loss:
  delta: 1.0
  dist_weight: 1.0
  level: 3
  name: l1
  reduction: batch_mean
  samples: 4096
  subset: null
  symmetric: sample
  weights: uniform
  weights_from: null
  weights_ramp: 0.5
method: null
model:
  activation: grid_relu
  activation_resolution: 6
  backbone: efficientnet_lite0
  backbone_stages: 6
  channels: 256
  equivariant: true
  head: wigner
  head_options: {}
  hidden: 8
  image_size: 64
  lmax: 6
  mapper: spherical
  mapper_options:
    eval_subset: null
    interpolation: gaussian
    level: 2
    normalization: mean
    train_subset: 20
  num_classes: 0
  pretrained: true
  s2_filter: harmonic
  so3_kernel_max_beta: 0.39269908169872414
module:
  _target_: equipose.platform.PoseModule
  channels_last: true
  class_names:
  - bathtub
  - bed
  - chair
  - desk
  - dresser
  - monitor
  - night_stand
  - sofa
  - table
  - toilet
  compile: false
  data:
    channels: null
    dataset: modelnet10_synth
    label_frame: object_to_camera
    normalize: imagenet
  loglik_level: null
  loss:
    delta: 1.0
    dist_weight: 1.0
    level: 3
    name: l1
    reduction: batch_mean
    samples: 4096
    subset: null
    symmetric: sample
    weights: uniform
    weights_from: null
    weights_ramp: 0.5
  model:
    activation: grid_relu
    activation_resolution: 6
    backbone: efficientnet_lite0
    backbone_stages: 6
    channels: 256
    equivariant: true
    head: wigner
    head_options: {}
    hidden: 8
    image_size: 64
    lmax: 6
    mapper: spherical
    mapper_options:
      eval_subset: null
      interpolation: gaussian
      level: 2
      normalization: mean
      train_subset: 20
    num_classes: 0
    pretrained: true
    s2_filter: harmonic
    so3_kernel_max_beta: 0.39269908169872414
  optimizer:
    _partial_: true
    _target_: torch.optim.AdamW
    fused: true
    lr: 0.001
    weight_decay: 0.01
  readout:
    cache_dtype: float32
    cache_wigner: false
    chunk_size: 65536
    grid: healpix
    grid_seed: 0
    grid_size: null
    level: 4
    method: hierarchical
    refine_steps: 10
    top_k: 8
  scheduler:
    T_max: 14
    _partial_: true
    _target_: torch.optim.lr_scheduler.CosineAnnealingLR
  scheduler_interval: epoch
name: cpu_tier
optimizer:
  _partial_: true
  _target_: torch.optim.AdamW
  fused: true
  lr: 0.001
  weight_decay: 0.01
paths:
  data_dir: <data_dir>
  log_dir: <log_dir>
  output_dir: <output_dir>
  records_dir: results/harmonic/records
  root_dir: <root_dir>
readout:
  cache_dtype: float32
  cache_wigner: false
  chunk_size: 65536
  grid: healpix
  grid_seed: 0
  grid_size: null
  level: 4
  method: hierarchical
  refine_steps: 10
  top_k: 8
resume: true
reuse_records: true
reuse_runs: true
scheduler:
  T_max: 14
  _partial_: true
  _target_: torch.optim.lr_scheduler.CosineAnnealingLR
seed: 0
skip_if_done: true
sweep_tag: ''
task: train
threads: null
trainer:
  _target_: lightning.Trainer
  accelerator: cpu
  accumulate_grad_batches: 1
  check_val_every_n_epoch: 1
  default_root_dir: <output_dir>
  detect_anomaly: false
  deterministic: false
  devices: 1
  enable_progress_bar: true
  fast_dev_run: false
  gradient_clip_val: null
  limit_test_batches: null
  limit_train_batches: null
  limit_val_batches: null
  log_every_n_steps: 10
  max_epochs: 14
  max_steps: -1
  max_time: null
  num_sanity_val_steps: 2
  overfit_batches: 0.0
  precision: 32-true
  profiler: null
  val_check_interval: null
