name: cosine
weights: paper
