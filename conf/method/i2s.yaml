# @package _global_
# image2sphere (Klee et al., ICLR 2023): the same equivariant trunk and Wigner-D output, trained
# with the distribution loss (cross-entropy over the level-3 SO(3) HEALPix grid).
defaults:
  - override /model/head: wigner
  - override /loss: dist
method: i2s
