name: joint
level: 3
subset: null
dist_weight: 1.0
