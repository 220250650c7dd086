name: l1
weights: paper
