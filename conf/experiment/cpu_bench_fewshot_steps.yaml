# @package _global_
# The CPU benchmark setting at equal optimizer steps (results/README, the fewshot_steps table):
# cpu_bench trains 3 epochs, so with k views per CAD model instead of 50 it takes k/50 of the
# recipe's steps, and the few-shot sweep measures data and training length together. Here every
# k trains the recipe's 1 689 steps (3 epochs of the 50-view set at batch 16), with the cosine
# schedule over those steps, and validation (which picks the checkpoint that is tested) after
# every 563 steps as in the recipe; only the number of distinct training images changes:
#   python train.py -m experiment=cpu_bench_fewshot_steps sweep=fewshot dataset.datamodule.views_per_model=3,10,50 method=ours,i2s
defaults:
  - cpu_bench
name: cpu_bench_fewshot_steps
trainer:
  max_epochs: -1             # no epoch limit: the run ends at max_steps
  max_steps: 1689
  check_val_every_n_epoch: null   # validate by steps, across epochs
  val_check_interval: 563
scheduler:
  T_max: ${trainer.max_steps}
module:
  scheduler_interval: step
