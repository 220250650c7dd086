# modelnet10-synth as the CPU recipes sample it (experiment=cpu_tier and cpu_early): 50 training
# views of each model and 3 test models a class; everything else is dataset/modelnet10_synth.yaml's
# (the tier adds its models' version 2 and its own folder).
defaults:
  - modelnet10_synth
  - _self_
datamodule:
  render:
    test_models_per_class: 3
    train_views: 50
