name: huber
weights: paper
delta: 1.0
