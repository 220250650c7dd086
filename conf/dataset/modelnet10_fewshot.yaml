# ModelNet10-SO(3) with k training views per CAD model (paper: 3 … 100)
defaults:
  - modelnet10
  - _self_
name: modelnet10_fewshot_${dataset.datamodule.views_per_model}v
datamodule:
  views_per_model: 10
