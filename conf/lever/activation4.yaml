# @package _global_
# A coarser grid for the SO(3) activation (resolution 6 → 4; equivariance error 2.4e-2 → 1.2e-1, README).
model:
  activation_resolution: 4
