"""Output parametrizations (the paper's Table 3 ablation).

Every head sits on the same equivariant trunk, whose output is an SO(3) coefficient vector
Ψ ∈ R^M; only the output size and the regression target change. ``wigner`` is Ψ itself (the
paper's model). The others add one linear layer ``M → k`` and regress a k-vector:

===========  ====  =============================================================
head         k     target of a rotation R / decoding to a rotation
===========  ====  =============================================================
wigner       M     ``flat_wigner(R)`` / readout on an SO(3) grid
euler        3     e3nn Y-X-Y angles (α, β, γ) / ``angles_to_matrix``
quaternion   4     scalar-first ``(w, x, y, z)``, ``w ≥ 0`` / normalise
axis_angle   4     unit axis and angle ``(n, θ)`` / normalise the axis
rotmat       9     R row-major / SVD projection onto SO(3)
rot6d        6     first two columns (Zhou et al.) / Gram-Schmidt
===========  ====  =============================================================

Each head's default loss is MSE on its target (the paper's ablation); a geodesic loss on the
decoded rotation is available for every head but ``wigner`` (:mod:`equipose.nn.losses`).
"""

from __future__ import annotations

import torch
from torch import nn

from equipose import so3

__all__ = ["PoseHead", "HEADS"]

HEADS = ("wigner", "euler", "quaternion", "axis_angle", "rotmat", "rot6d")
_SIZES = {"euler": 3, "quaternion": 4, "axis_angle": 4, "rotmat": 9, "rot6d": 6}


class PoseHead(nn.Module):
    """Maps the trunk's Ψ (B, M) to the head's raw output (B, k), with target and decoding.

    Parameters
    ----------
    name : str
        One of :data:`HEADS`.
    lmax : int
        Degree of Ψ.

    Notes
    -----
    Targets and decodings are in the network's frame (:mod:`equipose.nn.label_frame`); the
    Wigner head's Ψ is read out by :class:`equipose.so3.Readout`, which the head does not hold.
    """

    def __init__(self, name: str, lmax: int):
        super().__init__()
        if name not in HEADS:
            raise ValueError(f"`head` must be one of {HEADS}, got {name!r}.")
        self.name, self.lmax = name, lmax
        m = so3.wigner_dim(lmax)
        self.out_dim = m if name == "wigner" else _SIZES[name]
        self.linear = None if name == "wigner" else nn.Linear(m, self.out_dim)

    @property
    def default_loss(self) -> str:
        return "mse"

    def forward(self, psi: torch.Tensor) -> torch.Tensor:
        return psi if self.linear is None else self.linear(psi)

    def target(self, rotations: torch.Tensor) -> torch.Tensor:
        """Regression target (..., k) of rotations (..., 3, 3)."""
        if self.name == "wigner":
            return so3.flat_wigner(rotations, self.lmax)
        if self.name == "euler":
            return torch.stack(so3.matrix_to_angles(rotations), dim=-1)
        if self.name == "quaternion":
            return so3.matrix_to_quaternion(rotations)
        if self.name == "axis_angle":
            axis, angle = so3.matrix_to_axis_angle(rotations)
            return torch.cat([axis, angle[..., None]], dim=-1)
        if self.name == "rotmat":
            return rotations.flatten(-2)
        return so3.matrix_to_rot6d(rotations)

    def to_rotation(self, raw: torch.Tensor) -> torch.Tensor:
        """Decode raw outputs (B, k) to rotations (B, 3, 3), differentiably; the ``wigner`` head's
        Ψ needs a grid readout (:class:`equipose.so3.Readout`) instead."""
        if self.name == "wigner":
            raise ValueError("the wigner head's output is read out on an SO(3) grid: use equipose.so3.Readout "
                             "(PoseModule.predict_rotations), not PoseHead.to_rotation.")
        if self.name == "euler":
            return so3.angles_to_matrix(raw[..., 0], raw[..., 1], raw[..., 2])
        if self.name == "quaternion":
            return so3.quaternion_to_matrix(raw + _nonzero(raw))
        if self.name == "axis_angle":
            return so3.rotvec_to_matrix(torch.nn.functional.normalize(raw[..., :3], dim=-1, eps=1e-8) * raw[..., 3:])
        if self.name == "rotmat":
            return so3.project_to_so3(raw.reshape(*raw.shape[:-1], 3, 3))
        return so3.rot6d_to_matrix(raw)


def _nonzero(q: torch.Tensor) -> torch.Tensor:
    """A tiny offset on w where a predicted quaternion is exactly zero (decodes to identity)."""
    zero = (q.norm(dim=-1, keepdim=True) < 1e-12).to(q.dtype)
    return zero * torch.nn.functional.pad(torch.ones_like(q[..., :1]), (0, q.shape[-1] - 1))

