# Training entry point: python train.py [group=choice ...] [key=value ...]
#   python train.py                                  # paper model on the rendered modelnet10_synth
#   python train.py dataset=pascal loss=huber
#   python train.py experiment=modelnet10_resnet50
#   python train.py -m sweep=loss                    # an ablation sweep (one job per setting)
defaults:
  - train_schema         # structured config (equipose/platform/schema.py): types are checked
  - _self_
  - paths: default
  - dataset: modelnet10_synth
  - model: default
  - loss: mse
  - grid: healpix
  - optimizer: sgd
  - scheduler: step
  - trainer: cpu
  - logger: wandb
  - callbacks: default
  - hydra: default
  - experiment: null
  - sweep: null

task: train
name: ${dataset.name}
seed: 0
lmax: 6
image_size: 224
batch_size: 64
# readout at validation and test: hierarchical | flat (on `grid`) | refine
readout:
  method: hierarchical
  level: 5
ckpt_path: null          # "last" resumes the run in this output directory
skip_if_done: true       # a job whose metrics.json holds test metrics is not run again
