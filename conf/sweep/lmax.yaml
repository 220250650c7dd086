# @package _global_
# L sweep 1..14: python train.py -m experiment=modelnet10_ablation sweep=lmax; report --table lmax
hydra:
  sweeper:
    params:
      lmax: range(1,15)
