# @package _global_
# The CPU recipe (conf/recipe/cpu.yaml) on SYMSOL I at 64², rendered on first use:
#   python train.py experiment=cpu_tier_symsol1                       # one run, seed 0
#   python train.py -m experiment=cpu_tier_symsol1 sweep=symsol_loss   # results/former/symsol1.md
#   python train.py -m experiment=cpu_tier_symsol1 sweep=methods       # results/former/symsol1_methods.md
# The data: the five SYMSOL I shapes, 1 000 training and 60 test views each, and the
# log-likelihood read on the level-3 grid (36 864 cells) instead of the paper's level 5
# (docs/fidelity.md).
# Trained 7 epochs (4 375 steps of 5 000 images at batch 8), as its published rows were: the
# tier's 14 were chosen on modelnet10-synth, and SYMSOL's convergence has not been measured.
defaults:
  - /recipe/cpu
  - override /dataset: symsol1
name: cpu_tier_symsol1
trainer:
  max_epochs: 7
dataset:
  loglik_level: 3
  datamodule:
    root: ${paths.data_dir}/symsol_${image_size}
    render:
      shapes: [tet, cube, icosa, cone, cyl]
      train_views: 1000
      test_views: 60
      image_size: ${image_size}
