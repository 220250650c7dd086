# The cluster path on this machine: submitit's local executor, the same launcher plugin as
# hydra/launcher=slurm (each job a submitit job in its own process, its logs under
# <sweep>/.submitit/<job id>/), without a scheduler:
#   python train.py -m hydra/launcher=local seed=0,1
defaults:
  - submitit_local

timeout_min: 60
cpus_per_task: 1
gpus_per_node: 0
tasks_per_node: 1
nodes: 1
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
