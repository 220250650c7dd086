# @package _global_
# The CPU tier's recipe on a folder of your own meshes rendered at 64² (one file per class):
#   python -m equipose.render meshes my_meshes/ --out data/meshes_64 --image-size 64
#   python train.py experiment=cpu_tier_meshes
# The real-mesh check of results/former/real_meshes.md is this on make real-meshes' folder:
# experiment=cpu_tier_real_meshes.
defaults:
  - cpu_tier
  - override /dataset: meshes
name: cpu_tier_meshes
dataset:
  datamodule:
    root: ${paths.data_dir}/meshes_64
    render: null             # a folder rendered by python -m equipose.render meshes, not modelnet10-synth
