# @package _global_
# The paper's recipe, without its data and backbone: conf/train.yaml's defaults are the paper's
# (SGD with Nesterov momentum 0.9 at lr 0.1, ×0.1 every 30 epochs, batch 64, 224², the spherical
# mapper, L = 6, eq. 1 with the readout's degree weights); this adds the ImageNet weights and the
# paper's 50 epochs (ModelNet10-SO(3), SYMSOL); the experiments add the backbone and the data
# (PASCAL3D+: 80 epochs). Departures: docs/fidelity.md (a).
model:
  pretrained: true
trainer:
  max_epochs: 50
