# The paper's protocol: argmax over every rotation of the level-5 SO(3) HEALPix grid
# (2 359 296 rotations, 1.875°): python eval.py ckpt_path=... readout=paper
method: flat
level: 5
grid: healpix
grid_size: null
grid_seed: 0
top_k: 8
