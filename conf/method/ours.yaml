# @package _global_
# The paper: the equivariant trunk, Wigner-D head, MSE regression of the Wigner-D coefficients.
#   python train.py method=ours      (methods side by side: sweep=methods)
defaults:
  - override /model/head: wigner
  - override /loss: mse
method: ours
