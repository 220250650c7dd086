# @package _global_
# Equivariant layers vs two 1x1 convs (paper Table 5, first group): python train.py -m experiment=modelnet10_ablation sweep=equivariant; report --table equivariant
hydra:
  sweeper:
    params:
      model.equivariant: true,false
