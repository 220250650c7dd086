# @package _global_
# The peers on one backbone, data and metrics (paper Table 1 / SYMSOL rows as reference):
#   python train.py -m experiment=cpu_early sweep=methods        (add sweep=... seeds via seed=0,1,2)
#   python -m equipose.report <multirun dir> --table methods
hydra:
  sweeper:
    params:
      method: ours,i2s,ipdf,fisher,laplace
