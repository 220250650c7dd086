name: geodesic
weights: paper
