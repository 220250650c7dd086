# @package model
backbone: resnet50
pretrained: false   # true loads ImageNet weights from the torch hub cache (never downloads)
