# @package _global_
# Few-shot views per CAD model: python train.py -m experiment=modelnet10_fewshot sweep=fewshot
hydra:
  sweeper:
    params:
      dataset.datamodule.views_per_model: 3,5,10,20,30,40,50,70,90,100
