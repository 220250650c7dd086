# @package _global_
# Spherical mapper vs MLP (Fourier projection): python train.py -m experiment=modelnet10_ablation sweep=mapper; report --table mapper
hydra:
  sweeper:
    params:
      model/mapper: spherical,mlp
