# @package _global_
# The backbone in PyTorch's default NCHW layout: what the channels-last (NHWC) layout, every
# recipe's default since it measured 1.12× the images/s of the demo and 1.14× at the paper's
# ResNet-50 224² on 2 CPU cores, is measured against (python -m equipose.bench levers).
module:
  channels_last: false
