# @package _global_
# The main job on the embedded default, CPU-sized (make demo):
#   python train.py experiment=demo
# Renders modelnet10_synth at 64² on first use, trains ResNet-18 + the equivariant head with the
# Wigner-D regression loss (degree 1, the rotation itself, weighted up), evaluates on held-out models.
defaults:
  - override /dataset: modelnet10_synth
  - override /model/backbone: resnet18
  - override /optimizer: adamw
  - override /scheduler: cosine
name: demo
image_size: 64
batch_size: 16
model:
  channels: 256
  activation_resolution: 6
loss:
  weights: [1.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25]
readout:
  level: 4
trainer:
  max_epochs: 3
dataset:
  datamodule:
    render:
      models_per_class: 10
      test_models_per_class: 3
      train_views: 100
      test_views: 20
