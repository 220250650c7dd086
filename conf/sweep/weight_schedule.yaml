# @package _global_
# The coarse-to-fine degree weights (results/weight_schedule.md, docs/fidelity.md): eq. 1
# with the readout's weights throughout (loss.weights_from=null, the default: Table 1's ours
# runs, shared from their records) against the schedule that starts from the unit blocks
# (loss.weights_from=paper) and reaches them after the first half of training (loss.weights_ramp):
#   python train.py -m experiment=cpu_tier sweep=weight_schedule seed=0,1,2 reuse_runs=true reuse_records=true \
#     paths.records_dir=results/records   (python -m equipose.reproduce weight_schedule)
hydra:
  sweeper:
    params:
      loss.weights_from: null,paper
