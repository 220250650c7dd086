# @package _global_
# Argmax vs gradient ascent (evaluation of one checkpoint): python eval.py -m ckpt_path=<ckpt> sweep=readout; report --table readout
hydra:
  sweeper:
    params:
      readout.method: flat,hierarchical,refine
