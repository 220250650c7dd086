# @package _global_
# The CPU recipe, without its data: the paper's method (eq. 1 with the readout's degree weights,
# image2sphere's harmonic S² filter, one equivalent rotation drawn per sample, the spherical mapper
# with 20 random hemisphere points in training) at the size two CPU cores train to convergence. Every departure from the paper
# here is forced by the CPU and listed in docs/fidelity.md (b) with its measured effect: the
# backbone (EfficientNet-Lite0 with ImageNet weights from its wheel, cut after block 6), 64²
# images, batch 8, AdamW + cosine, the epochs (chosen by results/former/convergence.md), 256 channels,
# a 6-point SO(3) activation grid and the hierarchical readout to level 4.
# Used by experiment=cpu_tier (modelnet10-synth), cpu_tier_symsol1 (SYMSOL I), cpu_tier_meshes
# (your meshes) and, with its departures, cpu_early (results/early).
defaults:
  - override /model/backbone: efficientnet_lite0
  - override /model/mapper: spherical
  - override /optimizer: adamw
  - override /scheduler: cosine
image_size: 64
batch_size: 8
model:
  backbone_stages: 6
  channels: 256
  activation_resolution: 6
readout:
  level: 4
trainer:
  max_epochs: 14         # results/former/convergence.md: 13.4 ± 0.5° at 14 epochs, 23.1 ± 2.8° at 7
dataset:
  datamodule:
    normalize: imagenet      # the pretrained backbone's input statistics (gray as three channels)
hydra:
  sweeper:
    params:
      seed: 0,1,2
