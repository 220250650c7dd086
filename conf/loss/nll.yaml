# Negative log-likelihood of a density head (model/head=ipdf|fisher|laplace); equipose/nn/losses.py.
name: nll
samples: 4096   # IPDF: random rotations beside the truth per image and step (its paper: 4096)
