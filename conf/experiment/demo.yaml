# @package _global_
# The main job on the embedded default, CPU-sized (make demo):
#   python train.py experiment=demo
# Renders modelnet10_synth at 64² on first use (20 CAD models × 50 views per class for training,
# 3 held-out models × 20 views per class for testing), trains ResNet-18 + the equivariant head
# with the Wigner-D regression loss (degree 1, the rotation itself, weighted up) and evaluates on
# the held-out models. The backbone keeps layer1..layer2 (an 8 × 8 feature map, as fine as the
# paper's 7 × 7 at 224²): with the whole ResNet-18 a 64² image leaves a 2 × 2 map, and the
# spherical mapper has almost no geometry to lift onto the sphere — that variant was still at
# ~100° median after 12 minutes on both cores, a training loss the 8 × 8 one reached in 5 minutes
# on one core. Measured result and timing: README, "The main job, measured".
defaults:
  - override /dataset: modelnet10_synth
  - override /model/backbone: resnet18
  - override /optimizer: adamw
  - override /scheduler: cosine
name: demo
image_size: 64
batch_size: 16
model:
  backbone_stages: 2
  channels: 256
  activation_resolution: 6
  mapper_options:
    train_subset: null      # every hemisphere point in training too (20 random ones is a strong regulariser)
loss:
  weights: [1.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25]
readout:
  level: 4
trainer:
  max_epochs: 7
dataset:
  datamodule:
    render:
      models_per_class: 20
      test_models_per_class: 3
      train_views: 50
      test_views: 20
