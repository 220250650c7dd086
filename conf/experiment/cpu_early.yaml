# @package _global_
# The early-training setting of results/early/ (every table before the CPU tier): 3 epochs on
# version 1 of modelnet10-synth's models, with the two departures from the paper those tables
# were measured with — the degree weights [1, 8, 4, 2, 1, 0.5, 0.25] on the per-degree mean errors
# (loss.weights=degree1_heavy) and symmetric targets as the minimum over the set
# (loss.symmetric=set) — the spherical mapper on every hemisphere point in training, and the
# spatial S² filter of every run before the harmonic one. Kept to
# re-run those tables; the findings are on experiment=cpu_tier (docs/fidelity.md).
#   python train.py -m experiment=cpu_early sweep=parametrization|loss|methods|...
defaults:
  - /recipe/cpu
  - override /dataset: modelnet10_synth_cpu   # 50 views a model, 3 test models a class; version 1 of the models
  - override /model/mapper: spherical_dense   # every hemisphere point in training
name: cpu_early
batch_size: 16
model:
  s2_filter: spatial   # the S² filter every early table was measured with (the tier's: harmonic)
loss:
  weights: degree1_heavy
  symmetric: set
trainer:
  max_epochs: 3
