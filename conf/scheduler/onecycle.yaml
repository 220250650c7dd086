# One-cycle (Smith & Topin 2019): warm-up over the first pct_start of the run to max_lr, then
# cosine annealing to max_lr / final_div_factor, stepped every optimizer step. total_steps: null
# is filled in by PoseModule from the Trainer (max_epochs × batches per epoch).
_target_: torch.optim.lr_scheduler.OneCycleLR
_partial_: true
max_lr: ${optimizer.lr}
total_steps: null
pct_start: 0.15
anneal_strategy: cos
div_factor: 25.0
final_div_factor: 1000.0
cycle_momentum: false
