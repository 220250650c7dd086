"""``equipose.data`` — datasets read from their real on-disk formats into tensors.

Items are dicts: ``img`` (C, H, W) float, ``rot`` (3, 3) float (object rotation in the camera
frame), ``cls`` (int), and for SYMSOL ``rot_equiv`` (n, 3, 3).
"""

from ._draws import EpochIndex, EpochSubset, item_rng
from ._lmdb import LmdbReader, close_lmdb_environments, open_lmdb_environments
from .images import IMAGENET_MEAN, IMAGENET_STD, NORMALIZATIONS, decode_image, to_tensor
from .modelnet import CLASSES as MODELNET10_CLASSES
from .modelnet import FEW_SHOT_VIEWS, ModelNet10SO3
from .pascal3d import PASCAL_CLASSES, Pascal3D, viewpoint_to_rotation
from .symsol import SHAPES as SYMSOL_SHAPES
from .symsol import SYMSOL_I, SYMSOL_II, Symsol, collate_symsol

__all__ = [
    "ModelNet10SO3", "MODELNET10_CLASSES", "FEW_SHOT_VIEWS",
    "Pascal3D", "PASCAL_CLASSES", "viewpoint_to_rotation",
    "Symsol", "SYMSOL_I", "SYMSOL_II", "SYMSOL_SHAPES", "collate_symsol",
    "EpochIndex", "EpochSubset", "item_rng", "LmdbReader", "open_lmdb_environments", "close_lmdb_environments",
    "decode_image", "to_tensor", "NORMALIZATIONS", "IMAGENET_MEAN", "IMAGENET_STD",
]
