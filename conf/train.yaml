# Training entry point: python train.py [group=choice ...] [key=value ...]
#   python train.py                                  # paper model on the rendered modelnet10_synth
#   python train.py dataset=pascal loss=huber
#   python train.py experiment=modelnet10_resnet50
#   python train.py -m experiment=modelnet10_ablation sweep=loss   # an ablation sweep (one job per setting)
#   python train.py debug=fdr                        # one batch of everything (also debug=overfit|limit|profiler)
defaults:
  - train_schema         # structured config (equipose/platform/schema.py): types are checked
  - _self_
  - paths: default
  - dataset: modelnet10_synth
  - model: default
  - loss: mse
  - readout: default     # readout=paper: the paper's flat argmax over the level-5 HEALPix grid
  - optimizer: sgd
  - scheduler: step
  - trainer: cpu
  - logger: wandb
  - callbacks: default
  - module: default
  - hydra: default
  - method: null         # method=ours|i2s|ipdf|fisher|laplace: head + loss of one method (the peers as baselines)
  - experiment: null
  - lever: none          # lever=ema|compile|nchw|batch32|batch8|activation4|activation8: one recipe change (sweep=levers)
  - sweep: null
  - debug: null
  - override hydra/sweeper: equipose   # the basic sweeper, refusing a folder of another sweep (hydra_plugins/equipose_sweeper)

task: train
name: ${dataset.name}
seed: 0
threads: null           # torch threads of this job; null: torch's default, or the cores ÷ n_jobs under hydra/launcher=parallel
lmax: 6
image_size: 224
batch_size: 64
ckpt_path: null          # "last" resumes the run in this output directory (also automatic, see `resume`)
resume: true             # an unfinished run whose folder has checkpoints/last.ckpt continues from it
skip_if_done: true       # a job whose metrics.json holds test metrics is not run again
reuse_runs: false        # true: a job whose settings a finished run under paths.log_dir trained is copied from it, not trained again
reuse_records: false     # true: as reuse_runs, and where runs/ has no such run, its published record under paths.records_dir (metrics only)
sweep_tag: ""            # appended to the multirun folder name (it is otherwise the same for the same command)
