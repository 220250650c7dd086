# @package _global_
# SYMSOL I at CPU scale in the early-training setting of results/early (python -m equipose.reproduce symsol1_methods):
#   python -m equipose.render symsol --out data/symsol_64 --image-size 64 --train-views 1000 --test-views 60
#   python train.py -m experiment=cpu_early_symsol1 sweep=methods
# The cpu_early recipe (the CPU recipe at batch 16 for 3 epochs, every hemisphere point in
# training) on 5 000 training images; the log-likelihood is
# read on the level-3 grid (36 864 cells, 7.5°) instead of the paper's level 5, which the IPDF
# head could not score on 2 cores (2.4 M MLP evaluations per image).
defaults:
  - /recipe/cpu
  - override /dataset: symsol1
  - override /model/mapper: spherical_dense   # every hemisphere point in training
name: cpu_early_symsol1
batch_size: 16
model:
  s2_filter: spatial   # the S² filter every early table was measured with (the tier's: harmonic)
loss:
  weights: mean      # the early tables' Wigner loss: the mean over the M coefficients (eq. 1 sums)
  symmetric: set     # ... and the whole set of equivalent rotations (the paper draws one): results/early
trainer:
  max_epochs: 3
dataset:
  loglik_level: 3
  datamodule:
    root: ${paths.data_dir}/symsol_64
    num_workers: 2
