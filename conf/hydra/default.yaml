# runs/<task>/<name>/<timestamp>/ for single runs, and for multiruns
# runs/<task>/multirun/<experiment>-<sweep>[-<hash of the other overrides>]<sweep_tag>/<job number>/:
# the same command always writes into the same folder, so re-running it skips finished jobs and
# resumes unfinished ones from their last.ckpt (sweep_tag='_${now:%Y-%m-%d_%H-%M-%S}' for a new one).
run:
  dir: ${paths.log_dir}/${task}/${name}/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.log_dir}/${task}/multirun/${equipose.sweep_id:${hydra.runtime.choices.experiment},${hydra.runtime.choices.sweep},${hydra.overrides.task}}${sweep_tag}
  subdir: ${hydra.job.num}
job:
  chdir: false
# .hydra/ of each run is written by equipose once the run passes its checks (a refused re-run
# leaves a finished run's record untouched): equipose.platform.outputs.write_hydra_files
output_subdir: null
# a run folder in a place that cannot be written stops with one line before Hydra creates it
callbacks:
  output_folder:
    _target_: equipose.platform.folders.OutputFolderCheck
