name: dist    # the training grid, level 3 (36 864 rotations), every point (subset: null): the schema's defaults
