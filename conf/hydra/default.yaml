# runs/<task>/<experiment>/<timestamp>/ and runs/<task>/multirun/<timestamp>/<n>/
run:
  dir: ${paths.log_dir}/${task}/${name}/${now:%Y-%m-%d_%H-%M-%S}
sweep:
  dir: ${paths.log_dir}/${task}/multirun/${now:%Y-%m-%d_%H-%M-%S}
  subdir: ${hydra.job.num}
job:
  chdir: false
