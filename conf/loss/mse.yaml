name: mse
# weights (w_l of eq. 1 per coefficient) default to the schema's `uniform`: the same weight on every
# coefficient of the flat layout, the one the readout uses (equipose/nn/losses.py, docs/fidelity.md);
# the other readings: paper (1/(2l+1)², unit blocks) | wigner_d | per_degree | mean | degree1_heavy | [w_0, ..., w_L]
symmetric: sample  # equivalent rotations: sample (one per sample and step, the paper's) | set
