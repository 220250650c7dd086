# Cluster sweeps through SLURM (needs the `cluster` extra: pip install -e '.[cluster]'):
#   python train.py -m hydra/launcher=slurm hydra.launcher.partition=<partition> sweep=seeds
# One SLURM job per sweep job; with trainer=ddp set tasks_per_node = trainer.devices.
defaults:
  - submitit_slurm

timeout_min: 1440
nodes: 1
tasks_per_node: 1
gpus_per_node: 1
cpus_per_task: 8
mem_gb: 64
partition: null
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
