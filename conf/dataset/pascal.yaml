# PASCAL3D+ release 1.1 in data/PASCAL3D+_release1.1, RenderForCNN images in data/syn_images_cropped_bkg_overlaid
name: pascal
class_names: [aeroplane, bicycle, boat, bottle, bus, car, chair, diningtable, motorbike, sofa, train, tvmonitor]
invert_labels: true   # train on Rᵀ: object-to-camera labels of equipose's PASCAL3D+ conversion (equipose/platform/module.py)
loglik_level: null
datamodule:
  _target_: equipose.platform.Pascal3DDataModule
  root: ${paths.data_dir}/PASCAL3D+_release1.1
  synthetic_root: ${paths.data_dir}/syn_images_cropped_bkg_overlaid
  synthetic_ratio: 0.75
  image_size: ${image_size}
  batch_size: ${batch_size}
  num_workers: 4
  val_fraction: 0.05
  normalize: imagenet
  seed: ${seed}
