# @package model
# image2sphere's HarmonicS2Projector (the paper's "Fourier projection" ablation): pooled
# features → MLP → S² harmonics → ReLU on the sphere (e3nn S2Activation, 20-point grid)
mapper: mlp
mapper_options:
  hidden: 512
  s2_activation: true
  s2_resolution: 20
