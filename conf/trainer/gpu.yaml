defaults:
  - cpu
  - _self_
accelerator: gpu
devices: 1
precision: 32-true
