task: train
name: cpu_tier
seed: 0
image_size: 64
batch_size: 8
readout:
  method: hierarchical
  level: 4
  grid: healpix
  grid_size: null
  grid_seed: 0
  top_k: 8
  refine_steps: 10
  cache_wigner: false
  cache_dtype: float32
  chunk_size: 65536
dataset:
  name: modelnet10_synth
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
  label_frame: object_to_camera
  loglik_level: null
  datamodule:
    _target_: equipose.platform.ModelNet10DataModule
    label_frame: ${dataset.label_frame}
    root: ${paths.data_dir}/modelnet10_synth_v2_${image_size}
    image_size: ${image_size}
    normalize: imagenet
    channels: null
    views_per_model: null
    batch_size: ${batch_size}
    num_workers: ${equipose.cpus:2}
    val_fraction: 0.1
    seed: ${seed}
    render:
      models_per_class: 20
      test_models_per_class: 3
      train_views: 50
      test_views: 20
      image_size: ${image_size}
      seed: 0
      models_version: 2
paths:
  root_dir: ${hydra:runtime.cwd}
  data_dir: ${paths.root_dir}/data
  log_dir: ${paths.root_dir}/runs
  output_dir: ${hydra:runtime.output_dir}
trainer:
  _target_: lightning.Trainer
  accelerator: cpu
  devices: 1
  max_epochs: 14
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
logger:
  wandb:
    _target_: lightning.pytorch.loggers.WandbLogger
    project: equipose
    name: ${name}
    save_dir: ${paths.output_dir}
    offline: true
    log_model: false
callbacks:
  checkpoint:
    _target_: lightning.pytorch.callbacks.ModelCheckpoint
    dirpath: ${paths.output_dir}/checkpoints
    filename: epoch{epoch:03d}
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
  epoch_line:
    _target_: equipose.platform.callbacks.EpochProgressLine
    always: false
sweep_tag: ''
lmax: 6
method: null
ckpt_path: null
resume: true
skip_if_done: true
model:
  lmax: 6
  image_size: 64
  backbone: efficientnet_lite0
  backbone_stages: 6
  pretrained: true
  channels: 256
  mapper: spherical
  mapper_options:
    level: 2
    interpolation: gaussian
    train_subset: 20
    eval_subset: null
    normalization: mean
  hidden: 8
  activation: grid_relu
  activation_resolution: 6
  so3_kernel_max_beta: 0.39269908169872414
  equivariant: true
  head: wigner
  num_classes: 0
  head_options: {}
loss:
  name: mse
  weights: paper
  symmetric: sample
  delta: 1.0
  level: 3
  subset: null
  dist_weight: 1.0
  samples: 4096
optimizer:
  _target_: torch.optim.AdamW
  _partial_: true
  lr: 0.001
  weight_decay: 0.01
scheduler:
  _target_: torch.optim.lr_scheduler.CosineAnnealingLR
  _partial_: true
  T_max: 14
module:
  _target_: equipose.platform.PoseModule
  model: ${model}
  loss: ${loss}
  readout: ${readout}
  optimizer: ${optimizer}
  scheduler: ${scheduler}
  scheduler_interval: epoch
  channels_last: true
  compile: false
  class_names: ${dataset.class_names}
  loglik_level: ${dataset.loglik_level}
  data:
    dataset: ${dataset.name}
    label_frame: ${dataset.label_frame}
    normalize: ${oc.select:dataset.datamodule.normalize,none}
    channels: ${oc.select:dataset.datamodule.channels,null}
