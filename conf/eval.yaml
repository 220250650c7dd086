# Evaluation entry point: python eval.py ckpt_path=PATH [dataset=...] [readout=paper] [readout.level=...]
# Image size, normalisation and channels come from the checkpoint unless given here.
defaults:
  - eval_schema
  - _self_
  - paths: default
  - dataset: modelnet10_synth
  - readout: default
  - trainer: cpu
  - logger: none
  - hydra: eval           # hydra/default with the checkpoint in a sweep folder's name
  - sweep: null
  - override hydra/sweeper: equipose   # the basic sweeper, refusing a folder of another sweep (hydra_plugins/equipose_sweeper)

task: eval
name: ${dataset.name}
seed: 0
threads: null           # torch threads of this job; null: torch's default, or the cores ÷ n_jobs under hydra/launcher=parallel
image_size: null         # null: the checkpoint's
batch_size: 64
ckpt_path: ???
sweep_tag: ""
