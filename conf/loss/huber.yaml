name: huber
weights: uniform
delta: 1.0
