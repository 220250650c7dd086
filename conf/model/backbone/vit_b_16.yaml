# @package model
backbone: vit_b_16
pretrained: false   # true loads ImageNet weights from the torch hub cache (never downloads)
