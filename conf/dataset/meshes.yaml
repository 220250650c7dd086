# Any folder of meshes rendered with python -m equipose.render meshes FOLDER --out data/meshes.
# ModelNet10-SO(3)'s settings (dataset/modelnet10.yaml): the render job writes its layout; the
# classes are the files, one model each, so validation holds out views.
defaults:
  - modelnet10
  - _self_
name: meshes
class_names: auto
datamodule:
  root: ${paths.data_dir}/meshes
  class_names: auto
  num_workers: ${equipose.cpus:2}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  in_memory: true          # decoded once at setup (4 kB an image at 64²), batches in this process: no workers
  val_fraction: 0.1
  val_by: view             # one model per class (a file each): hold out views, not whole classes
