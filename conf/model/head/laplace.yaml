# @package model
# Rotation Laplace (Yin et al., ICLR 2023): pooled features → MLP → A (3×3); equipose/nn/density_heads.py.
head: laplace
head_options:
  hidden: 256
