kind: random
size: 2359296
seed: 0
