# @package _global_
# The degree weights on the tier at 3 × its budget (results/converged_weights.md): the
# readout's weights (uniform, the default) against the unit blocks (paper) and the plain D^l
# matrices (wigner_d) on image2sphere's harmonic S² filter, 42 epochs, the recipe's three seeds
# (uniform's rows are the 42-epoch ours runs of convergence_methods, shared):
#   python train.py -m experiment=cpu_tier sweep=converged_weights; report --table converged_weights
hydra:
  sweeper:
    params:
      loss.weights: uniform,paper,wigner_d
      trainer.max_epochs: 42
