# @package _global_
# Backbone ResNet vs ViT: python train.py -m experiment=modelnet10_ablation sweep=backbone; report --table backbone
hydra:
  sweeper:
    params:
      model/backbone: resnet50,resnet101,vit_b_16
