"""``equipose.nn`` — the modules of the equivariant pose predictor, its ablations and losses.

Built on :mod:`equipose.so3`; no Lightning or Hydra here. See :class:`PosePredictor` (the
paper's model), :class:`DensityPredictor` (the peers'), :func:`build_predictor` (either, from a
model configuration) and :class:`RotationHead` (what every head gives).
"""

from .activations import SO3GridActivation, SO3NormActivation
from .backbones import BACKBONES, Backbone, pretrained_weights_path
from .convolutions import S2_FILTERS, S2Conv, SO3Conv
from .density_heads import DENSITY_HEADS, IPDFHead, MatrixDensityHead
from .heads import HEADS, PoseHead, RotationHead
from .irreps import rotate_s2, rotate_so3, s2_irreps, so3_irreps
from .mappers import MAPPERS, MLPMapper, SphericalMapper
from .predictor import (ACTIVATIONS, DensityPredictor, EquivariantTrunk, NonEquivariantTrunk, PosePredictor, build_predictor,
                        predictor_defaults)

__all__ = [
    "PosePredictor", "DensityPredictor", "build_predictor", "predictor_defaults", "EquivariantTrunk", "NonEquivariantTrunk", "ACTIVATIONS",
    "Backbone", "BACKBONES", "pretrained_weights_path",
    "SphericalMapper", "MLPMapper", "MAPPERS",
    "S2_FILTERS", "S2Conv", "SO3Conv", "SO3GridActivation", "SO3NormActivation",
    "RotationHead", "PoseHead", "HEADS", "DENSITY_HEADS", "IPDFHead", "MatrixDensityHead",
    "s2_irreps", "so3_irreps", "rotate_s2", "rotate_so3",
]
