"""equipose — SO(3)-equivariant single-image orientation estimation by direct Wigner-D
harmonics prediction.

Layers, each importing only from those above it:

- :mod:`equipose.so3` — pure SO(3) math (rotations, Wigner-D, grids, readouts, distributions);
- :mod:`equipose.nn` — modules: the equivariant pose predictor, its ablations and losses.
"""

__version__ = "0.1.0"
