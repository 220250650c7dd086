# @package _global_
# The CPU tier: the CPU recipe (conf/recipe/cpu.yaml) on modelnet10-synth version 2 at 64²,
# rendered on first use.
#   python train.py experiment=cpu_tier                       # one run, seed 0
#   python train.py -m experiment=cpu_tier sweep=<table>      # a table, seeds 0,1,2
defaults:
  - /recipe/cpu
  - override /dataset: modelnet10_synth_cpu   # 50 views a model, 3 test models a class
name: cpu_tier
dataset:
  datamodule:
    root: ${paths.data_dir}/modelnet10_synth_v2_${image_size}
    render:
      models_version: 2      # desks, monitors and sofas with the parts that tell front from back
