# @package _global_
# A finer grid for the SO(3) activation (resolution 6 → 8; equivariance error 2.4e-2 → 9.2e-3, README).
model:
  activation_resolution: 8
