# paper: x0.1 every 30 epochs
_target_: torch.optim.lr_scheduler.StepLR
_partial_: true
step_size: 30
gamma: 0.1
