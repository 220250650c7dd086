# SYMSOL I (IPDF raw layout) in data/symsol; render with python -m equipose.render symsol
name: symsol1
class_names: [tet, cube, icosa, cone, cyl, sphereX, cylO, tetX]
invert_labels: true   # train on Rᵀ: object-to-camera labels of equipose's renderer (set false for IPDF's release) (equipose/platform/module.py)
loglik_level: 5
datamodule:
  _target_: equipose.platform.SymsolDataModule
  root: ${paths.data_dir}/symsol
  shapes: [tet, cube, icosa, cone, cyl]
  image_size: ${image_size}
  batch_size: ${batch_size}
  num_workers: 4
  val_fraction: 0.02
  seed: ${seed}
