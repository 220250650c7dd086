# @package _global_
# Channels-last (NHWC) backbone weights and inputs (trainer=gpu turns it on by itself; so do the demo and
# cpu_bench recipes, where it measured 1.12× the images/s on 2 CPU cores).
module:
  channels_last: true
