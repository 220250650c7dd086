# @package _global_
# Half the recipe's batch (16 → 8), same learning rate: twice the optimizer steps per epoch.
batch_size: 8
