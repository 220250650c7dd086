# @package _global_
# Paper Table 4 (loss function): python train.py -m experiment=modelnet10_ablation sweep=loss; report --table loss
hydra:
  sweeper:
    params:
      loss: mse,l1,huber,cosine,geodesic,dist,joint
