_target_: torch.optim.AdamW
_partial_: true
lr: 0.001
weight_decay: 0.01
fused: true   # one kernel over every parameter (CPU and CUDA): the same update to float rounding, 3-10× faster a step
