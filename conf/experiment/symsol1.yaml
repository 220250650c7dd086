# @package _global_
# SYMSOL I, one loss per run (paper: wigner, dist, joint):
#   python train.py experiment=symsol1 loss=mse|dist|joint
# all three as the paper's table: python train.py -m experiment=symsol1 sweep=symsol_loss
defaults:
  - /recipe/paper
  - override /dataset: symsol1
  - override /model/backbone: resnet50
name: symsol1_${loss.name}
