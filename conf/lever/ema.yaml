# @package _global_
# Weight EMA: Lightning's EMAWeightAveraging keeps an exponential moving average of the weights
# (decay 0.995: about the last 200 steps), validates and tests with it and saves it as the
# checkpoint's weights (the raw ones stay in the checkpoint for resuming).
callbacks:
  ema:
    _target_: lightning.pytorch.callbacks.EMAWeightAveraging
    decay: 0.995
