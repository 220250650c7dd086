# @package _global_
# torch.compile of the predictor when fitting starts (PoseModule compile=true; eager fallback per part).
module:
  compile: true
