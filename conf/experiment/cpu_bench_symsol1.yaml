# @package _global_
# SYMSOL I at CPU scale in the early-training setting of results/early (python -m equipose.reproduce symsol1_methods):
#   python -m equipose.render symsol --out data/symsol_64 --image-size 64 --train-views 1000 --test-views 60
#   python train.py -m experiment=cpu_bench_symsol1 sweep=methods
# The cpu_bench recipe (EfficientNet-Lite0 ImageNet weights cut after block 6, 64², batch 16,
# AdamW 1e-3 cosine, 3 epochs, seeds 0,1,2) on 5 000 training images; the log-likelihood is
# read on the level-3 grid (36 864 cells, 7.5°) instead of the paper's level 5, which the IPDF
# head could not score on 2 cores (2.4 M MLP evaluations per image).
defaults:
  - override /dataset: symsol1
  - override /model/backbone: efficientnet_lite0
  - override /model/mapper: spherical_dense
  - override /optimizer: adamw
  - override /scheduler: cosine
name: cpu_bench_symsol1
image_size: 64
batch_size: 16
model:
  backbone_stages: 6
  channels: 256
  activation_resolution: 6
loss:
  weights: mean      # the early tables' Wigner loss: the mean over the M coefficients (eq. 1 sums)
  symmetric: set     # ... and the whole set of equivalent rotations (the paper draws one): results/early
readout:
  level: 4
trainer:
  max_epochs: 3
dataset:
  loglik_level: 3
  datamodule:
    root: ${paths.data_dir}/symsol_64
    normalize: imagenet
    num_workers: 2
hydra:
  sweeper:
    params:
      seed: 0,1,2
