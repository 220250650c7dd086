# @package _global_
# The CPU benchmark setting of the ablation tables and the methods comparison (README, "The CPU
# benchmark setting"): the demo's data, backbone and recipe, 3 epochs (≈ 4 min a run on 2 cores),
# and three seeds for every row of a sweep, seeds outermost (seed 0 of every row first):
#   python train.py -m experiment=cpu_bench sweep=parametrization|loss|methods|...
#   python train.py experiment=cpu_bench            # one run, seed 0
defaults:
  - demo
name: cpu_bench
trainer:
  max_epochs: 3
hydra:
  sweeper:
    params:
      seed: 0,1,2
