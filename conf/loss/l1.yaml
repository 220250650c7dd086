name: l1
weights: uniform
