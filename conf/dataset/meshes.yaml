# Any folder of meshes rendered with python -m equipose.render meshes FOLDER --out data/meshes
name: meshes
class_names: auto
invert_labels: true   # train on Rᵀ: object-to-camera labels of equipose's renderer (equipose/platform/module.py)
loglik_level: null
datamodule:
  _target_: equipose.platform.ModelNet10DataModule
  root: ${paths.data_dir}/meshes
  class_names: auto
  image_size: ${image_size}
  batch_size: ${batch_size}
  num_workers: 2
  val_fraction: 0.1
  seed: ${seed}
