# @package _global_
# Inference grid level 0..6 (evaluation of one checkpoint): python eval.py -m ckpt_path=<ckpt> sweep=grid_level; report --table grid_level
hydra:
  sweeper:
    params:
      readout.method: flat
      readout.level: range(0,7)
