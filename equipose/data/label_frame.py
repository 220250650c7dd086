"""The label convention — of every dataset, and of the network — in one place: the conversion
of releases that store the other rotation, and the one place the network's transpose lives.

Every dataset of :mod:`equipose.data` returns **object-to-camera** rotations acting on column
vectors, in the camera axes of :mod:`equipose.render.camera`: a model point p is seen at
``p_cam = R p`` (camera looking along −y, image columns along +x, image rows along +z). A
release whose stored rotation is the other one (camera-to-object, ``Rᵀ``) is converted at load
time; ``label_frame`` names what the files on disk hold:

=====================  ===================================================================
``object_to_camera``   stored R maps model points into the camera frame (kept as is)
``camera_to_object``   stored R maps camera axes into the model frame (transposed on load)
=====================  ===================================================================

How each release is read (its own definition → ours):

- ModelNet10-SO(3) (Liao et al. 2019), LMDB ``viewID2quat.pkl`` and image2sphere's npz
  ``rots``: each view renders the CAD model turned by the stored rotation in front of a fixed
  camera, i.e. the model-to-camera rotation → ``object_to_camera``. equipose's rendered sets
  (``python -m equipose.render``) write the same layout with the same meaning.
- PASCAL3D+ release 1.1: azimuth / elevation / in-plane theta of the toolkit's ``project_3d``,
  converted by :func:`equipose.data.pascal3d.viewpoint_to_rotation` into the model-to-camera
  rotation (checked against ``project_3d`` in the tests) → always ``object_to_camera``.
- SYMSOL (IPDF), ``rotations.npz``: the rotations of the solid that produce each image, i.e.
  the object's pose in front of the camera → ``object_to_camera``; equipose's renderer writes
  the same.

The releases' camera axes are their renderers' own (Blender for ModelNet10-SO(3), IPDF's for
SYMSOL) and could not be compared with ours here, where no copy of either release exists. A
fixed change of camera axes C turns a stored R into ``C R``: the network still learns it, but
the in-plane symmetry the equivariant trunk is built for then holds only if C keeps the optical
axis (±y). equipose's own renders follow :mod:`equipose.render.camera` exactly (tested).

How to tell which one a dataset of your own uses: take an image whose label is not the
identity, and a model point p that is visible in it. If ``R p`` (in the axes above) lands where
the point appears in the image, the files hold ``object_to_camera``; if ``Rᵀ p`` does, they hold
``camera_to_object`` (``dataset.label_frame=camera_to_object``).
"""

from __future__ import annotations

from enum import Enum

import numpy as np
import torch

__all__ = ["LabelFrame", "LABEL_FRAMES", "check_label_frame", "to_object_to_camera", "label_to_network",
           "network_to_label"]


class LabelFrame(str, Enum):
    """What the rotations stored by a release mean (see the module docstring)."""

    object_to_camera = "object_to_camera"
    camera_to_object = "camera_to_object"

    def __str__(self) -> str:  # interpolates and prints as its value
        return self.value


LABEL_FRAMES = tuple(f.value for f in LabelFrame)


def check_label_frame(frame, name: str = "label_frame") -> str:
    """``frame`` as one of :data:`LABEL_FRAMES`, or a ``ValueError`` naming the option."""
    value = getattr(frame, "value", frame)
    if value not in LABEL_FRAMES:
        raise ValueError(f"`{name}` must be one of {LABEL_FRAMES}, got {frame!r}.")
    return value


def to_object_to_camera(rotations: np.ndarray, frame) -> np.ndarray:
    """Stored rotations (..., 3, 3) in ``frame`` → object-to-camera rotations (a new array)."""
    rotations = np.asarray(rotations)
    if check_label_frame(frame) == "camera_to_object":
        return np.ascontiguousarray(np.swapaxes(rotations, -1, -2))
    return rotations.copy()


def label_to_network(rotations: torch.Tensor) -> torch.Tensor:
    """Label rotations (..., 3, 3), object-to-camera, → the network's rotations ``Rᵀ``."""
    return rotations.transpose(-1, -2)


def network_to_label(rotations: torch.Tensor) -> torch.Tensor:
    """The network's rotations (..., 3, 3) — readouts, grid points — → label rotations."""
    return rotations.transpose(-1, -2)
