# PASCAL3D+ release 1.1 in data/PASCAL3D+_release1.1, RenderForCNN images in data/syn_images_cropped_bkg_overlaid
name: pascal
class_names: [aeroplane, bicycle, boat, bottle, bus, car, chair, diningtable, motorbike, sofa, train, tvmonitor]
label_frame: object_to_camera   # viewpoints are converted to object-to-camera rotations (equipose/data/pascal3d.py); no other value
loglik_level: null
datamodule:
  _target_: equipose.platform.Pascal3DDataModule
  label_frame: ${dataset.label_frame}
  root: ${paths.data_dir}/PASCAL3D+_release1.1
  synthetic_root: ${paths.data_dir}/syn_images_cropped_bkg_overlaid
  synthetic_ratio: 0.75
  image_size: ${image_size}
  batch_size: ${batch_size}
  num_workers: ${equipose.cpus:4}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  val_fraction: 0.05
  normalize: imagenet
  seed: ${seed}
