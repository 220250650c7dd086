# The paper's protocol: argmax over every rotation of the level-5 SO(3) HEALPix grid
# (2 359 296 rotations, 1.875°): python eval.py ckpt_path=... readout=paper
# (level 5, the HEALPix grid: the schema's defaults)
method: flat
cache_wigner: ${equipose.on_gpu:${trainer.accelerator}}  # on a GPU the grid's Wigner matrix stays on the device ...
cache_dtype: float16   # ... in half precision: 2.1 GB instead of 4.3 GB (the same argmax cells as float32, tested)
