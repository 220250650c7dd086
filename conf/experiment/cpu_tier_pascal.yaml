# @package _global_
# The CPU tier on the PASCAL3D+ stand-in (python -m equipose.render pascal3d-synth, rendered on
# first use into data/pascal3d_synth/): the CPU recipe (conf/recipe/cpu.yaml) with the release's
# training mix — PASCAL train, ImageNet train and val, RenderForCNN images at 75 % — and its test
# split (PASCAL val). A stand-in: its numbers say the pipeline works, not how PASCAL3D+ scores.
#   python train.py experiment=cpu_tier_pascal loss=huber
#   python train.py -m experiment=cpu_tier_pascal sweep=pascal_methods      # ours vs image2sphere, seeds 0,1,2
defaults:
  - /recipe/cpu
  - override /dataset: pascal
name: cpu_tier_pascal
dataset:
  datamodule:
    root: ${paths.data_dir}/pascal3d_synth/PASCAL3D+_release1.1
    synthetic_root: ${paths.data_dir}/pascal3d_synth/syn_images_cropped_bkg_overlaid
    stand_in: true
