# How Ψ̂ becomes a rotation at validation, test, predict and in the plots (equipose.so3.Readout):
# coarse to fine over the nested SO(3) HEALPix grid to level 5 (1.875°); its cost and its
# agreement with the paper's flat argmax: docs/benchmarks.md (make bench). Every key is the
# schema's default (ReadoutSchema, equipose/platform/schema.py):
#   method: hierarchical   # flat | hierarchical | refine
#   level: 5               # SO(3) HEALPix level 0..7 (72·8^level rotations; 7: hierarchical only in practice)
#   grid: healpix          # flat only: healpix | random | fibonacci
#   grid_size: null        # random / fibonacci: rotations (default: the HEALPix size of `level`)
#   grid_seed: 0
#   top_k: 8
