# @package _global_
# Few-shot ModelNet10-SO(3), k views per CAD model (default 10): python train.py experiment=modelnet10_fewshot
defaults:
  - /recipe/paper
  - override /dataset: modelnet10_fewshot
  - override /model/backbone: resnet50
name: modelnet10_fewshot
