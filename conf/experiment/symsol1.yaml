# @package _global_
# SYMSOL I, one loss per run (paper: wigner, dist, joint):
#   python train.py experiment=symsol1 loss=mse|dist|joint
defaults:
  - override /dataset: symsol1
  - override /model/backbone: resnet50
name: symsol1_${loss.name}
model:
  pretrained: true
trainer:
  max_epochs: 50
