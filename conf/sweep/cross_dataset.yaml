# @package _global_
# Cross-dataset evaluation of one checkpoint: python eval.py -m ckpt_path=<ckpt> sweep=cross_dataset
hydra:
  sweeper:
    params:
      dataset: modelnet10,modelnet10_synth,pascal
