# PASCAL3D+ release 1.1 in data/PASCAL3D+_release1.1, RenderForCNN images in data/syn_images_cropped_bkg_overlaid.
# Without them, dataset.datamodule.stand_in=true renders a stand-in in the release's layout there on
# first use (python -m equipose.render pascal3d-synth; procedural models of the 12 classes, no download);
# a release found there is read as it is and never written into.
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
  stand_in: false          # true: render the stand-in into root (and synthetic_root) when root is missing
  render:                  # the stand-in's settings (equipose/render/pascal_job.py), images per class
    pascal_train: 40
    pascal_val: 40         # the test split
    imagenet_train: 80
    imagenet_val: 40
    models_per_class: 8
    synthetic_models_per_class: 10
    synthetic_views_per_model: 60
    seed: 0
