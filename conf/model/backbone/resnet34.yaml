# @package model
backbone: resnet34
pretrained: false   # true loads ImageNet weights from the torch hub cache (never downloads)
