name: mse
weights: paper     # w_l of eq. 1 per coefficient: paper (1/(2l+1)²) | wigner_d | uniform | per_degree | degree1_heavy | [w_0, ..., w_L]
symmetric: sample  # equivalent rotations: sample (one per sample and step, the paper's) | set
