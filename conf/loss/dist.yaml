name: dist
level: 3        # training grid: 36 864 rotations
subset: null
