# SYMSOL II (IPDF raw layout) in data/symsol; render with python -m equipose.render symsol.
# SYMSOL I's settings (dataset/symsol1.yaml) with its own shapes.
defaults:
  - symsol1
  - _self_
name: symsol2
datamodule:
  shapes: [sphereX, cylO, tetX]
