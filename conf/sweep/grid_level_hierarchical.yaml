# @package _global_
# The hierarchical readout's grid level 0..7 (evaluation of Table 1's checkpoints; level 7: 151 M
# rotations, 0.47°, which no flat grid matrix holds): python eval.py -m ckpt_path=<ckpts> sweep=grid_level_hierarchical
hydra:
  sweeper:
    params:
      readout.method: hierarchical
      readout.level: range(0,8)
