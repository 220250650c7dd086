name: mse
# eq. 1; every other key is the schema's default (equipose/platform/schema.py): weights `uniform`, the
# same weight on every coefficient of the flat layout, the one the readout uses (equipose/nn/losses.py,
# docs/fidelity.md; the other readings: paper (1/(2l+1)², unit blocks) | wigner_d | per_degree | mean |
# degree1_heavy | [w_0, ..., w_L]); symmetric `sample` (one equivalent rotation per sample and step,
# the paper's | set); reduction `batch_mean` (eq. 1 per sample, averaged over the batch | mean | sum)
