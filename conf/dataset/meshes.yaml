# Any folder of meshes rendered with python -m equipose.render meshes FOLDER --out data/meshes
name: meshes
class_names: auto
label_frame: object_to_camera   # what the files store (equipose/data/label_frame.py); camera_to_object is transposed on load
loglik_level: null
datamodule:
  _target_: equipose.platform.ModelNet10DataModule
  label_frame: ${dataset.label_frame}
  root: ${paths.data_dir}/meshes
  class_names: auto
  image_size: ${image_size}
  normalize: none          # none | imagenet (pretrained backbones)
  channels: null           # 1 or 3; null: as stored (gray = 1)
  batch_size: ${batch_size}
  num_workers: ${equipose.cpus:2}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  in_memory: true          # decoded once at setup (4 kB an image at 64²), batches in this process: no workers
  val_fraction: 0.1
  val_by: view             # one model per class (a file each): hold out views, not whole classes
  seed: ${seed}
