# @package _global_
# ModelNet10-SO(3), ResNet-101 (paper main table): python train.py experiment=modelnet10_resnet101
defaults:
  - /recipe/paper
  - override /dataset: modelnet10
  - override /model/backbone: resnet101
name: modelnet10_resnet101
