# @package model
backbone: resnet101
pretrained: false   # true loads ImageNet weights from the torch hub cache (never downloads)
