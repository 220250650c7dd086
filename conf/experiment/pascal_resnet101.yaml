# @package _global_
# PASCAL3D+, ResNet-101, 80 epochs (paper main table): python train.py experiment=pascal_resnet101
defaults:
  - /recipe/paper
  - override /dataset: pascal
  - override /model/backbone: resnet101
name: pascal_resnet101
trainer:
  max_epochs: 80
