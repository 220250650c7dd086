# @package _global_
# The CPU tier's convergence table (results/convergence.md): the same recipe trained 3, 7 and 14
# epochs (the cosine schedule over each run's own length), two seeds:
#   python train.py -m experiment=cpu_tier sweep=convergence; report --table convergence
hydra:
  sweeper:
    params:
      seed: 0,1
      trainer.max_epochs: 3,7,14
