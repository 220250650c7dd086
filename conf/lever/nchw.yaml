# @package _global_
# The backbone in PyTorch's default NCHW layout: what the channels-last (NHWC) layout, every
# recipe's default, is measured against (python -m equipose.bench levers; the figures that made
# it the default: docs/benchmarks.md).
module:
  channels_last: false
