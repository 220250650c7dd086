# @package _global_
# The degree weights on the real meshes at the tier's budget and at 3 × it (results/
# real_meshes_weights.md): the readout's weights (uniform, the default) against the unit blocks
# (paper) on image2sphere's harmonic S² filter, 14 and 42 epochs (each its own cosine schedule),
# the recipe's three seeds — the converged-budget check on data the default was not chosen on:
#   python train.py -m experiment=cpu_tier_real_meshes sweep=real_meshes_weights; report --table real_meshes_weights
hydra:
  sweeper:
    params:
      loss.weights: uniform,paper
      trainer.max_epochs: 14,42
