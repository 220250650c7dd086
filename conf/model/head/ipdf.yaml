# @package model
# IPDF (Murphy et al., ICML 2021) on the pooled feature map: equipose/nn/density_heads.py.
# The paper's scoring MLP is 4 × 256 after the first layer; 2 here keeps the CPU recipes in minutes.
head: ipdf
head_options:
  hidden: 256
  layers: 2
  frequencies: 3
