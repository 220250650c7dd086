# Negative log-likelihood of a density head (model/head=ipdf|fisher|laplace); equipose/nn/losses.py.
# samples (IPDF: random rotations beside the truth per image and step): the schema's 4096, its paper's.
name: nll
