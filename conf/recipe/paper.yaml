# @package _global_
# The paper's recipe, without its data and backbone: conf/train.yaml's defaults are the paper's
# (SGD with Nesterov momentum 0.9 at lr 0.1, ×0.1 every 30 epochs, batch 64, 224², the spherical
# mapper, L = 6, eq. 1 with the paper's degree weights); the experiments add the ImageNet
# backbone, the data and the epochs. Departures: docs/fidelity.md (a).
model:
  pretrained: true
