"""Where the label frame meets the network frame — the one place the transpose lives.

**Labels** (every dataset, every user-facing output: metrics, ``predictions.csv``, predict,
plots) are **object-to-camera** rotations acting on column vectors, in the camera axes of
:mod:`equipose.render.camera` (the camera looks along −y; image columns run along +x, image
rows along +z): a model point p is seen at ``p_cam = R p``. An in-plane image turn is the
camera-frame rotation ``g = R_y(θ)`` and changes a label R to ``g R``.

**The network** works in the other frame. Its equivariant trunk maps a rotation g of its S²
input to ``Ψ^l → Ψ^l D^l(g)ᵀ``, i.e. ``flat_wigner(X) → flat_wigner(X gᵀ)``. The rotation that
moves that way under an in-plane turn is ``X = Rᵀ`` (camera-to-object): ``(g R)ᵀ = Rᵀ gᵀ``. So
the network is trained on ``flat_wigner(Rᵀ)`` (or on any head's target of ``Rᵀ``), and every
rotation read out of it — a readout's argmax, a grid of a distribution — is transposed back.

Losses, readouts, log-likelihoods, plots, predict, eval and the benchmarks call these two
functions and nothing else to cross between the frames.
"""

from __future__ import annotations

import torch

__all__ = ["label_to_network", "network_to_label"]


def label_to_network(rotations: torch.Tensor) -> torch.Tensor:
    """Label rotations (..., 3, 3), object-to-camera, → the network's rotations ``Rᵀ``."""
    return rotations.transpose(-1, -2)


def network_to_label(rotations: torch.Tensor) -> torch.Tensor:
    """The network's rotations (..., 3, 3) — readouts, grid points — → label rotations."""
    return rotations.transpose(-1, -2)
