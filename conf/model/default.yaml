# The paper's predictor; sub-groups: model/backbone, model/mapper, model/head.
# Every other key and its default comes from the schema, itself derived from the predictors'
# signatures (equipose.nn.predictor_defaults): channels 512, hidden 8, activation grid_relu
# (grid_relu | norm | none), activation_resolution 10, s2_filter harmonic (image2sphere's | spatial),
# so3_kernel_max_beta π/8 = 22.5°,
# equivariant true, num_classes 0 (> 0: one-hot class embedding, image2sphere), and
# backbone_stages 4 (the whole ResNet; model/backbone may set its own, e.g. efficientnet_lite0).
defaults:
  - schema
  - backbone: resnet50
  - mapper: spherical
  - head: wigner
  - _self_
lmax: ${lmax}
image_size: ${image_size}
