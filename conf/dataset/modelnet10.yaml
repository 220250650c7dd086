# ModelNet10-SO(3) (Liao et al.): the official LMDB release in data/ModelNet10-SO3
name: modelnet10
class_names: [bathtub, bed, chair, desk, dresser, monitor, night_stand, sofa, table, toilet]
label_frame: object_to_camera   # what the files store (equipose/data/label_frame.py); camera_to_object is transposed on load
loglik_level: null
datamodule:
  _target_: equipose.platform.ModelNet10DataModule
  label_frame: ${dataset.label_frame}
  root: ${paths.data_dir}/ModelNet10-SO3
  image_size: ${image_size}
  normalize: none          # none | imagenet (pretrained backbones)
  channels: null           # 1 or 3; null: as stored (gray = 1)
  batch_size: ${batch_size}
  num_workers: ${equipose.cpus:4}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  val_fraction: 0.05
  seed: ${seed}
