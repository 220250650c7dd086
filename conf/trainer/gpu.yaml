# One GPU: bf16 mixed precision (Ampere and newer; use trainer.precision=16-mixed on older cards
# or 32-true for exact float32). Batches come from page-locked memory when CUDA is present
# (the DataModules), with the dataset's num_workers.
defaults:
  - cpu
  - _self_
accelerator: gpu
precision: bf16-mixed
