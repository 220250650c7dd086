"""equipose — SO(3)-equivariant single-image orientation estimation by direct Wigner-D
harmonics prediction.

Layers, each importing only from those above it:

- :mod:`equipose.so3` — pure SO(3) math (rotations, Wigner-D, grids, readouts, distributions);
- :mod:`equipose.nn` — modules: the equivariant pose predictor, its ablations and losses;
- :mod:`equipose.data` — datasets read from their real on-disk formats (and :mod:`equipose.render`,
  which renders datasets in those formats);
- :mod:`equipose.platform` — Lightning and Hydra.
"""

__version__ = "0.1.0"
