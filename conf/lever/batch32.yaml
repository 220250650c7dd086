# @package _global_
# Twice the recipe's batch (16 → 32), same learning rate: half the optimizer steps per epoch.
batch_size: 32
