# @package _global_
# Inference grid type (paper Table 5, second group): python eval.py -m ckpt_path=<ckpt> sweep=grid_type; report --table grid_type
hydra:
  sweeper:
    params:
      readout.method: flat
      readout.grid: healpix,random,fibonacci
