# @package _global_
# The training-recipe levers (conf/lever), each against the recipe as it is, at equal epochs:
#   python train.py -m experiment=cpu_early sweep=levers
#   python -m equipose.report runs/train/multirun/cpu_early-levers --table levers
# Their speed alone (images/s, compilation time; compile and nchw too):
#   python -m equipose.bench levers
hydra:
  sweeper:
    params:
      lever: none,ema,batch32,batch8,activation4,activation8
