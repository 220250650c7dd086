# Sweep jobs side by side on this machine (Hydra's joblib launcher, a core dependency):
#   python train.py -m experiment=cpu_tier sweep=<table> hydra/launcher=parallel
# n_jobs jobs run at once, each with the usable cores ÷ n_jobs torch threads (`threads=null`,
# equipose.platform.threads) and its own DataLoader workers. Which is faster here, this or the
# basic launcher's one job at a time with every core, is measured by
#   python -m equipose.bench sweep      (docs/benchmarks.md)
# Skip and resume are the sweep's own either way: the folder and the jobs' records are the same.
defaults:
  - joblib

n_jobs: 2
backend: loky
prefer: processes
