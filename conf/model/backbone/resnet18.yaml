# @package model
backbone: resnet18
pretrained: false   # true loads ImageNet weights from the torch hub cache (never downloads)
