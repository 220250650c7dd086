# @package _global_
# Paper SYMSOL table (Wigner-D loss, distribution loss, both):
#   python train.py -m experiment=symsol1 sweep=symsol_loss; python -m equipose.report <dir> --table symsol1
#   python train.py -m experiment=symsol2 sweep=symsol_loss; python -m equipose.report <dir> --table symsol2
hydra:
  sweeper:
    params:
      loss: mse,dist,joint
