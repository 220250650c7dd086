name: mse
weights: uniform   # uniform | per_degree | [w_0, ..., w_L]
