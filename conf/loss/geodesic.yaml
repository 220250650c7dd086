name: geodesic
weights: uniform
