# ModelNet10-like models rendered here (python -m equipose.render modelnet10-synth); rendered
# into data/modelnet10_synth on first use. ModelNet10-SO(3)'s settings (dataset/modelnet10.yaml)
# with what a rendered set changes: its folder, its render settings, the views it keeps, decoding
# once into memory, and a 10 % validation split.
defaults:
  - modelnet10
  - _self_
name: modelnet10_synth
datamodule:
  root: ${paths.data_dir}/modelnet10_synth_${image_size}
  views_per_model: null    # the first N training views of every model (few-shot); null: all
  num_workers: ${equipose.cpus:2}   # this machine's cores less one, at most that (equipose.platform.schema.cpus)
  in_memory: true          # decoded once at setup (4 kB an image at 64²), batches in this process: no workers
  val_fraction: 0.1
  render:
    models_per_class: 20
    test_models_per_class: 5
    train_views: 100
    test_views: 20
    image_size: ${image_size}
    seed: 0
    models_version: 1      # the procedural models' version (equipose/render/shapes.py): 2 makes desk, monitor and sofa fronts tell apart
