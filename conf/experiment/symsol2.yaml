# @package _global_
# SYMSOL II, one loss per run (paper: wigner, dist, joint):
#   python train.py experiment=symsol2 loss=mse|dist|joint
# all three as the paper's table: python train.py -m experiment=symsol2 sweep=symsol_loss
defaults:
  - /recipe/paper
  - override /dataset: symsol2
  - override /model/backbone: resnet50
name: symsol2_${loss.name}
