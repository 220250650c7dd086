# @package _global_
# The CPU benchmark setting of the ablation tables and the methods comparison (README, "The CPU
# benchmark setting"): the demo's backbone and recipe on version 1 of modelnet10-synth's models
# (the data every table was measured on), 3 epochs (≈ 3 min a run on 2 cores),
# and three seeds for every row of a sweep, seeds outermost (seed 0 of every row first):
#   python train.py -m experiment=cpu_bench sweep=parametrization|loss|methods|...
#   python train.py experiment=cpu_bench            # one run, seed 0
defaults:
  - demo
name: cpu_bench
batch_size: 16               # the tables' recipe (every table in results/ was measured at batch 16; the demo moved to 8)
trainer:
  max_epochs: 3
dataset:
  datamodule:
    root: ${paths.data_dir}/modelnet10_synth_${image_size}   # the tables' folder
    render:
      models_version: 1        # the tables' models (the demo moved to version 2)
hydra:
  sweeper:
    params:
      seed: 0,1,2
