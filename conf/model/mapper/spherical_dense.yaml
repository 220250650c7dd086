# @package model
# The spherical mapper with every hemisphere point in training too (the demo and cpu_early: at
# 64² the 20 random points of the paper are a strong regulariser for a 3-epoch run).
mapper: spherical
mapper_options:
  level: 2
  interpolation: gaussian
  train_subset: null
  eval_subset: null
  normalization: mean
