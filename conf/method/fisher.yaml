# @package _global_
# Matrix Fisher (Mohlin et al., NeurIPS 2020): NLL of exp(tr(AᵀR)) / c(A); the mode UVᵀ is the prediction.
defaults:
  - override /model/head: fisher
  - override /loss: nll
method: fisher
