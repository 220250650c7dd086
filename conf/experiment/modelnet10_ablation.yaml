# @package _global_
# The ablation setting of the paper: ModelNet10-SO(3), 20 views per CAD model, ResNet-50.
#   python train.py experiment=modelnet10_ablation [sweep=...]
defaults:
  - /recipe/paper
  - override /dataset: modelnet10_fewshot
  - override /model/backbone: resnet50
name: modelnet10_ablation
dataset:
  datamodule:
    views_per_model: 20
