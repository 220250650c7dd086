# @package _global_
# The CPU tier's recipe (experiment=cpu_tier) on SYMSOL I at 64², rendered on first use:
#   python train.py experiment=cpu_tier_symsol1                       # one run, seed 0
#   python train.py -m experiment=cpu_tier_symsol1 sweep=symsol_loss   # results/symsol1.md
#   python train.py -m experiment=cpu_tier_symsol1 sweep=methods       # results/symsol1_methods.md
# The recipe's keys are cpu_tier's (tests/platform/test_experiments.py checks that they agree);
# the data: the five SYMSOL I shapes, 1 000 training and 60 test views each, and the
# log-likelihood read on the level-3 grid (36 864 cells) instead of the paper's level 5
# (docs/fidelity.md).
defaults:
  - override /dataset: symsol1
  - override /model/backbone: efficientnet_lite0
  - override /model/mapper: spherical
  - override /optimizer: adamw
  - override /scheduler: cosine
name: cpu_tier_symsol1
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
  loglik_level: 3
  datamodule:
    root: ${paths.data_dir}/symsol_${image_size}
    normalize: imagenet      # the pretrained backbone's input statistics (gray as three channels)
    render:
      shapes: [tet, cube, icosa, cone, cyl]
      train_views: 1000
      test_views: 60
      image_size: ${image_size}
hydra:
  sweeper:
    params:
      seed: 0,1,2
