# @package _global_
# The degree weights w_l of eq. 1 (results/former/weights.md): the paper's reading (1/(2l+1)², every
# degree's block normalised — also "equal per degree"), the loss on the plain D^l matrices
# (1/(2l+1)), plain uniform per coefficient (1), and the earlier recipe's list (degree1_heavy):
#   python train.py -m experiment=cpu_tier sweep=weights; report --table weights
hydra:
  sweeper:
    params:
      loss.weights: paper,wigner_d,uniform,degree1_heavy
