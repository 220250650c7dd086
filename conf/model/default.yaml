# The paper's predictor; sub-groups: model/backbone, model/mapper, model/head
defaults:
  - schema
  - backbone: resnet50
  - mapper: spherical
  - head: wigner
  - _self_
lmax: ${lmax}
image_size: ${image_size}
# backbone_stages (schema default 4 = the whole ResNet, the paper; 2 = an 8×8 map at 64², the CPU demo)
# is left to model/backbone, so that efficientnet_lite0 can bring its own (MBConv blocks kept)
channels: 512
hidden: 8
activation: grid_relu       # grid_relu | norm | none
activation_resolution: 10
so3_kernel_max_beta: 0.39269908169872414   # π/8 = 22.5°
equivariant: true
num_classes: 0              # > 0: one-hot class embedding (image2sphere); 0: class-agnostic (paper)
