# @package _global_
# Rotation Laplace (Yin et al., ICLR 2023): NLL of exp(−√tr(S − AᵀR)) / (√tr(S − AᵀR) F(A)); mode UVᵀ.
defaults:
  - override /model/head: laplace
  - override /loss: nll
method: laplace
