# @package model
mapper: spherical
mapper_options:
  level: 2
  interpolation: gaussian   # gaussian | bilinear
  train_subset: 20
  eval_subset: null         # null: every grid point in evaluation (deterministic)
  normalization: mean       # mean | sqrt (image2sphere)
