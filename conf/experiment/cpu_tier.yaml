# @package _global_
# The CPU tier: the paper's method (eq. 1 with the paper's degree weights, one equivalent rotation
# drawn per sample, the spherical mapper with 20 random hemisphere points in training) at the size
# two CPU cores train to convergence. Every departure from the paper here is forced by the CPU
# and listed in docs/fidelity.md with its measured effect: the backbone (EfficientNet-Lite0 with
# ImageNet weights from its wheel, cut after block 6), 64² images, batch 8, AdamW + cosine, the
# epochs (chosen by results/convergence.md), 256 channels, a 6-point SO(3) activation grid and the
# hierarchical readout to level 4.
#   python train.py experiment=cpu_tier                       # one run, seed 0
#   python train.py -m experiment=cpu_tier sweep=<table>      # a table, seeds 0,1,2
defaults:
  - override /dataset: modelnet10_synth
  - override /model/backbone: efficientnet_lite0
  - override /model/mapper: spherical
  - override /optimizer: adamw
  - override /scheduler: cosine
name: cpu_tier
image_size: 64
batch_size: 8
model:
  backbone_stages: 6
  channels: 256
  activation_resolution: 6
readout:
  level: 4
trainer:
  max_epochs: 7
dataset:
  datamodule:
    root: ${paths.data_dir}/modelnet10_synth_v2_${image_size}
    normalize: imagenet      # the pretrained backbone's input statistics (gray as three channels)
    render:
      models_version: 2      # desks, monitors and sofas with the parts that tell front from back
      models_per_class: 20
      test_models_per_class: 3
      train_views: 50
      test_views: 20
hydra:
  sweeper:
    params:
      seed: 0,1,2
