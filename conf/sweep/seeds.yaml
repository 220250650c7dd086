# @package _global_
# Five trials: python train.py -m experiment=<name> sweep=seeds
hydra:
  sweeper:
    params:
      seed: 0,1,2,3,4
