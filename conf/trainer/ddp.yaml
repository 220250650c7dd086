# multi-GPU / multi-node: trainer.devices=N trainer.num_nodes=M
defaults:
  - cpu
  - _self_
accelerator: auto
devices: 2
num_nodes: 1
strategy: ddp
sync_batchnorm: ${equipose.cuda_accelerator:${trainer.accelerator}}  # SyncBatchNorm needs CUDA modules: off on the CPU (gloo)
