# @package _global_
# Channels-last (NHWC) backbone weights and inputs on the CPU (trainer=gpu turns it on by itself).
module:
  channels_last: true
