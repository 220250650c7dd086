# @package _global_
# Paper Table 3 (output parametrization): python train.py -m experiment=modelnet10_ablation sweep=parametrization; report: python -m equipose.report <multirun dir> --table parametrization
hydra:
  sweeper:
    params:
      model/head: wigner,euler,quaternion,axis_angle,rotmat,rot6d
