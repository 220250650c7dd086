# SYMSOL II (IPDF raw layout) in data/symsol; render with python -m equipose.render symsol
name: symsol2
class_names: [tet, cube, icosa, cone, cyl, sphereX, cylO, tetX]
label_frame: object_to_camera   # what the files store (equipose/data/label_frame.py); camera_to_object is transposed on load
loglik_level: 5
datamodule:
  _target_: equipose.platform.SymsolDataModule
  label_frame: ${dataset.label_frame}
  root: ${paths.data_dir}/symsol
  shapes: [sphereX, cylO, tetX]
  image_size: ${image_size}
  normalize: none          # none | imagenet (pretrained backbones)
  batch_size: ${batch_size}
  num_workers: ${equipose.cpus:4}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  val_fraction: 0.02
  seed: ${seed}
