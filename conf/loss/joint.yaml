name: joint
weights: paper
level: 3
subset: null
dist_weight: 1.0
