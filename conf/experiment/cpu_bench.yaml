# @package _global_
# The early-training setting of results/early/ (every table before the CPU tier): 3 epochs on
# version 1 of modelnet10-synth's models, with the two departures from the paper those tables
# were measured with — the degree weights [1, 8, 4, 2, 1, 0.5, 0.25] on the per-degree mean errors
# (loss.weights=degree1_heavy) and symmetric targets as the minimum over the set
# (loss.symmetric=set) — and the spherical mapper on every hemisphere point in training. Kept to
# re-run those tables; the findings are on experiment=cpu_tier (docs/fidelity.md).
#   python train.py -m experiment=cpu_bench sweep=parametrization|loss|methods|...
defaults:
  - override /dataset: modelnet10_synth
  - override /model/backbone: efficientnet_lite0
  - override /model/mapper: spherical_dense
  - override /optimizer: adamw
  - override /scheduler: cosine
name: cpu_bench
image_size: 64
batch_size: 16
model:
  backbone_stages: 6
  channels: 256
  activation_resolution: 6
loss:
  weights: degree1_heavy
  symmetric: set
readout:
  level: 4
trainer:
  max_epochs: 3
dataset:
  datamodule:
    root: ${paths.data_dir}/modelnet10_synth_${image_size}
    normalize: imagenet
    render:
      models_version: 1
      models_per_class: 20
      test_models_per_class: 3
      train_views: 50
      test_views: 20
hydra:
  sweeper:
    params:
      seed: 0,1,2
