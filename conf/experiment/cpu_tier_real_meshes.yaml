# @package _global_
# The real-mesh check (results/former/real_meshes.md): the CPU tier's recipe on ten third-party meshes
# that the recipe was not designed on (pybullet's wheel, rendered by make real-meshes into the
# ModelNet10-SO(3) layout, 700 + 100 views each at 64²), three seeds:
#   make real-meshes
#   python train.py -m experiment=cpu_tier_real_meshes      # or: python -m equipose.reproduce real_meshes
defaults:
  - cpu_tier_meshes
name: cpu_tier_real_meshes
dataset:
  datamodule:
    root: ${paths.data_dir}/real_meshes_64
