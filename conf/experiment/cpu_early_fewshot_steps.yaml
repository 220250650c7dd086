# @package _global_
# The early-training setting at equal optimizer steps (results/README, the fewshot_steps table):
# cpu_early trains 3 epochs, so with k views per CAD model instead of 50 it takes k/50 of the
# recipe's steps, and the few-shot sweep measures data and training length together. Here every
# k trains the recipe's steps (3 epochs of the 50-view set at batch 16, computed from the render
# settings by ${equipose.epoch_steps:...}), with the cosine schedule over those steps, and
# validation (which picks the checkpoint that is tested) after every epoch's worth of them as in
# the recipe; only the number of distinct training images changes:
#   python train.py -m experiment=cpu_early_fewshot_steps sweep=fewshot dataset.datamodule.views_per_model=3,10,50 method=ours,i2s
defaults:
  - cpu_early
name: cpu_early_fewshot_steps
trainer:
  max_epochs: -1             # no epoch limit: the run ends at max_steps
  # cpu_early's 3 epochs of the full set (50 views per model), and one of them
  max_steps: ${equipose.epoch_steps:${dataset.class_names},${dataset.datamodule.render.models_per_class},${dataset.datamodule.render.train_views},${dataset.datamodule.val_fraction},${batch_size},3}
  check_val_every_n_epoch: null   # validate by steps, across epochs
  val_check_interval: ${equipose.epoch_steps:${dataset.class_names},${dataset.datamodule.render.models_per_class},${dataset.datamodule.render.train_views},${dataset.datamodule.val_fraction},${batch_size},1}
scheduler:
  T_max: ${trainer.max_steps}
module:
  scheduler_interval: step
