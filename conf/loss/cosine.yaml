name: cosine
weights: uniform
