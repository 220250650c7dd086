# @package _global_
# IPDF (Murphy et al., ICML 2021): an MLP scores (image feature, rotation) pairs; trained by the
# softmax over the truth and random rotations; read out coarse-to-fine on the HEALPix hierarchy
# (readout.level / top_k) or by flat argmax (readout.method=flat, IPDF's own evaluation).
defaults:
  - override /model/head: ipdf
  - override /loss: nll
method: ipdf
loss:
  samples: 1024   # the paper's 4096 at GPU scale; 1024 keeps a CPU step within 2× of the others
