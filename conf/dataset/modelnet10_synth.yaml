# ModelNet10-like models rendered here (python -m equipose.render modelnet10-synth); rendered
# into data/modelnet10_synth on first use.
name: modelnet10_synth
class_names: [bathtub, bed, chair, desk, dresser, monitor, night_stand, sofa, table, toilet]
label_frame: object_to_camera   # what the files store (equipose/data/label_frame.py); camera_to_object is transposed on load
loglik_level: null
datamodule:
  _target_: equipose.platform.ModelNet10DataModule
  label_frame: ${dataset.label_frame}
  root: ${paths.data_dir}/modelnet10_synth_${image_size}
  image_size: ${image_size}
  normalize: none          # none | imagenet (pretrained backbones)
  channels: null           # 1 or 3; null: as stored (gray = 1)
  views_per_model: null    # the first N training views of every model (few-shot); null: all
  batch_size: ${batch_size}
  num_workers: ${equipose.cpus:2}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  in_memory: true          # decoded once at setup (4 kB an image at 64²), batches in this process: no workers
  val_fraction: 0.1
  seed: ${seed}
  render:
    models_per_class: 20
    test_models_per_class: 5
    train_views: 100
    test_views: 20
    image_size: ${image_size}
    seed: 0
    models_version: 1      # the procedural models' version (equipose/render/shapes.py): 2 makes desk, monitor and sofa fronts tell apart
