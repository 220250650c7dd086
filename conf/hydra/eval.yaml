# The evaluation runs' layout: as hydra/default, but a sweep's folder name also hashes the
# checkpoint (ckpt_path), so that each checkpoint's evaluation sweep has its own folder.
defaults:
  - default
sweep:
  dir: ${paths.log_dir}/${task}/multirun/${equipose.sweep_id:null,${hydra.runtime.choices.sweep},${hydra.overrides.task},eval}${sweep_tag}
