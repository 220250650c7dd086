# @package _global_
# The main job on the embedded default, CPU-sized (make demo):
#   python train.py experiment=demo
# Renders modelnet10_synth at 64² on first use, version 2 of its models (desks, monitors and sofas
# with the parts that tell their front from their back; equipose/render/shapes.py), 20 CAD models
# × 50 views per class for training, 3 held-out models × 20 views per class for testing; trains
# EfficientNet-Lite0 (ImageNet weights from its wheel, the first 6 MBConv blocks: an 80-channel
# 4 × 4 map at 64²) + the equivariant head with the Wigner-D regression loss (degree 1, the
# rotation itself, weighted up), batch 8, and evaluates on the held-out models. Measured on this
# machine (2 cores, idle): 8.9 min of rendering, training and test (10.6 min for make demo on a
# fresh clone), 16.5° median on the classes without rotational symmetry, Acc@30 0.795 there (version 1 of the models, on which every table in results/ was
# measured: 29.5°, 0.645). README, "The main job, measured".
defaults:
  - override /dataset: modelnet10_synth
  - override /model/backbone: efficientnet_lite0
  - override /model/mapper: spherical_dense   # every hemisphere point in training too (20 random ones is a strong regulariser)
  - override /optimizer: adamw
  - override /scheduler: cosine
name: demo
image_size: 64
batch_size: 8              # twice the steps of batch 16 per epoch: better per minute here (README, "The main job, measured")
model:
  backbone_stages: 6
  channels: 256
  activation_resolution: 6
loss:
  weights: [1.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25]
readout:
  level: 4
trainer:
  max_epochs: 7
dataset:
  datamodule:
    root: ${paths.data_dir}/modelnet10_synth_v2_${image_size}
    normalize: imagenet      # the pretrained backbone's input statistics (gray as three channels)
    render:
      models_version: 2      # the models with a front (README, "The main job, measured"); 1 for the tables' data
      models_per_class: 20
      test_models_per_class: 3
      train_views: 50
      test_views: 20
