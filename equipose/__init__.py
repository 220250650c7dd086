"""equipose — SO(3)-equivariant single-image orientation estimation by direct Wigner-D
harmonics prediction.

Layers, each importing only from those above it:

- :mod:`equipose.so3` — pure SO(3) math (rotations, Wigner-D, grids, readouts, distributions);
- :mod:`equipose.nn` — modules: the equivariant pose predictor, its ablations and losses;
- :mod:`equipose.data` — datasets read from their real on-disk formats (and :mod:`equipose.render`,
  which renders datasets in those formats);
- :mod:`equipose.platform` — Lightning and Hydra; :mod:`equipose.api` on top of it, the Python
  entry: ``equipose.load(checkpoint).predict(images)``.
"""

__version__ = "0.1.0"

__all__ = ["load", "Predictor", "Prediction", "__version__"]


def __getattr__(name):
    """``equipose.load``, ``equipose.Predictor``, ``equipose.Prediction`` (:mod:`equipose.api`),
    imported on first use: ``import equipose`` alone loads no Lightning."""
    if name in ("load", "Predictor", "Prediction"):
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'equipose' has no attribute {name!r}")
