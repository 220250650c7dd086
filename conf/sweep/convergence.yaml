# @package _global_
# The CPU tier's convergence table (results/former/convergence.md): the same recipe trained 3, 7, 14 and
# 42 epochs (the cosine schedule over each run's own length), two seeds; 42 = 3 × 14 tests the
# rule "the schedule beyond which tripling the training moves the median by ≤ 2°":
#   python train.py -m experiment=cpu_tier sweep=convergence; report --table convergence
hydra:
  sweeper:
    params:
      seed: 0,1
      trainer.max_epochs: 3,7,14,42
