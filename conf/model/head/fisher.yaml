# @package model
# Matrix Fisher (Mohlin et al., NeurIPS 2020): pooled features → MLP → A (3×3); equipose/nn/density_heads.py.
head: fisher
head_options:
  hidden: 256
