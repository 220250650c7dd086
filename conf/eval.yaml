# Evaluation entry point: python eval.py ckpt_path=PATH [dataset=...] [readout.level=...]
defaults:
  - eval_schema
  - _self_
  - paths: default
  - dataset: modelnet10_synth
  - grid: healpix
  - trainer: cpu
  - logger: none
  - hydra: default
  - sweep: null

task: eval
name: ${dataset.name}
seed: 0
image_size: 224
batch_size: 64
readout:
  method: hierarchical
  level: 5
ckpt_path: ???
