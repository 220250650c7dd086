# @package _global_
# The main job (make demo): one run of the CPU tier (experiment=cpu_tier), seed 0, with the tier's
# whole schedule (14 epochs, results/former/convergence.md) — renders modelnet10_synth at 64² on first use
# (version 2 of the models, 20 CAD models × 50 views per class for training, 3 held-out models × 20
# views per class for testing), trains the paper's model with the CPU-sized backbone, and evaluates
# on the held-out models. Its settings are those of the seed-0 `ours` job of the tier's Table 1
# (results/methods.md).
# docs/demo.md has what it measures and how long it takes.
defaults:
  - cpu_tier
name: demo
