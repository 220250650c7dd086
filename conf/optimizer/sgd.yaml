# paper: SGD, Nesterov momentum 0.9, lr 0.1
_target_: torch.optim.SGD
_partial_: true
lr: 0.1
momentum: 0.9
nesterov: true
weight_decay: 0.0
fused: true   # one kernel over every parameter (CPU and CUDA): the same update to float rounding
