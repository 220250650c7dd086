# @package _global_
# ModelNet10-SO(3), ResNet-50 (paper main table): python train.py experiment=modelnet10_resnet50
defaults:
  - /recipe/paper
  - override /dataset: modelnet10
  - override /model/backbone: resnet50
name: modelnet10_resnet50
