"""The heads: what every head gives, and the output parametrizations (the paper's Table 3).

**The protocol** (:class:`RotationHead`). A head maps its input to a raw output (B, k) and
owns what that output means, so that the training module never asks which head it holds:

- :meth:`~RotationHead.rotations` — raw (B, k) → rotations (B, 3, 3) in the network's frame
  (:mod:`equipose.data.label_frame`), with the :class:`equipose.so3.Readout` where the head needs
  one (the Wigner head and IPDF search a grid; the others decode or take a mode);
- :attr:`~RotationHead.has_density` — whether the head predicts a distribution over SO(3);
  those that do give :meth:`~RotationHead.distribution` (probabilities on a HEALPix grid) and
  :meth:`~RotationHead.log_likelihood` (IPDF's measure, uniform = −2 ln π); those that do not
  say so by name when asked.

**The parametrizations** (:class:`PoseHead`). Every one sits on the same equivariant trunk,
whose output is an SO(3) coefficient vector Ψ ∈ R^M; only the output size and the regression
target change. ``wigner`` is Ψ itself (the paper's model). The others add one linear layer
``M → k`` and regress a k-vector:

===========  ====  =============================================================
head         k     target of a rotation R / decoding to a rotation
===========  ====  =============================================================
wigner       M     ``flat_wigner(R)`` / readout on an SO(3) grid
euler        3     Z-Y-Z angles (α, β, γ), ``R = R_z(α) R_y(β) R_z(γ)`` / the product
quaternion   4     scalar-first ``(w, x, y, z)``, ``w ≥ 0`` / normalise
axis_angle   4     unit axis and angle ``(n, θ)`` / normalise the axis
rotmat       9     R row-major / SVD projection onto SO(3)
rot6d        6     first two columns (Zhou et al.) / Gram-Schmidt
===========  ====  =============================================================

The Euler angles are the paper's (its appendix: ``R(α, β, γ) = R_z(α) R_y(β) R_z(γ)``, the
proper Z-Y-Z sequence, scipy's intrinsic ``"ZYZ"``), with α, γ ∈ (−π, π] and β ∈ [0, π].

Each head's default loss is MSE on its target (the paper's ablation); a geodesic loss on the
decoded rotation is available for every head but ``wigner`` (:mod:`equipose.nn.losses`). The
peers' density heads (IPDF, matrix Fisher, rotation Laplace) follow the same protocol
(:mod:`equipose.nn.density_heads`).
"""

from __future__ import annotations

import torch
from torch import nn

from equipose import so3

__all__ = ["RotationHead", "PoseHead", "HEADS", "zyz_to_matrix", "matrix_to_zyz"]

HEADS = ("wigner", "euler", "quaternion", "axis_angle", "rotmat", "rot6d")


class RotationHead(nn.Module):
    """What every head gives (see the module docstring); subclasses set ``name``, ``out_dim``
    and ``has_density`` and implement :meth:`rotations` (and, with a density,
    :meth:`distribution` and :meth:`log_likelihood`).

    Attributes
    ----------
    name : str
        The head's name in the configuration (``model.head``).
    out_dim : int
        k, the size of the raw output (B, k).
    has_density : bool
        True when the head predicts a distribution over SO(3).
    """

    name: str
    out_dim: int
    has_density: bool = False

    def rotations(self, raw: torch.Tensor, readout: so3.Readout | None = None) -> torch.Tensor:
        """Predicted rotations (B, 3, 3), network frame, from the raw output (B, k)."""
        raise NotImplementedError

    def distribution(self, raw: torch.Tensor, level: int) -> torch.Tensor:
        """Probabilities (B, N) at the points of ``so3.so3_healpix_grid(level)`` (network frame);
        rows sum to 1."""
        raise self.no_density_error("a distribution")

    def log_likelihood(self, raw: torch.Tensor, rotations: torch.Tensor, level: int,
                       n_equiv: torch.Tensor | None = None) -> torch.Tensor:
        """Log-likelihood (B,) of rotations (B, 3, 3) or sets (B, K, 3, 3), network frame, on
        IPDF's measure (uniform = −2 ln π); a set's mean over its first ``n_equiv`` members."""
        raise self.no_density_error("a log-likelihood")

    def no_density_error(self, what: str) -> ValueError:
        """The error of asking a head without a density for ``what`` (it names the head)."""
        return ValueError(f"the {self.name!r} head regresses one rotation and has no distribution over SO(3): "
                          f"{what} needs a distribution (model/head=wigner, or method=i2s|ipdf|fisher|laplace).")


# Z-Y-Z from e3nn's Y-X-Y: the cyclic axis permutation C (x → y → z → x) turns rotations about
# y into rotations about z and about x into about y, so R_z(α) R_y(β) R_z(γ) = C R_y(α) R_x(β) R_y(γ) Cᵀ.
_CYCLE = torch.tensor([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


def zyz_to_matrix(alpha: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
    """Z-Y-Z Euler angles (...) to rotations (..., 3, 3), ``R = R_z(α) R_y(β) R_z(γ)``."""
    c = _CYCLE.to(dtype=alpha.dtype, device=alpha.device)
    return c @ so3.angles_to_matrix(alpha, beta, gamma) @ c.T


def matrix_to_zyz(rotations: torch.Tensor) -> torch.Tensor:
    """Rotations (..., 3, 3) to Z-Y-Z Euler angles (..., 3) ``(α, β, γ)``, ``R = R_z(α) R_y(β) R_z(γ)``,
    α, γ ∈ (−π, π], β ∈ [0, π] (scipy's ``Rotation.as_euler("ZYZ")``)."""
    c = _CYCLE.to(dtype=rotations.dtype, device=rotations.device)
    return torch.stack(so3.matrix_to_angles(c.T @ rotations @ c), dim=-1)


def _axis_angle(rotations: torch.Tensor) -> torch.Tensor:
    axis, angle = so3.matrix_to_axis_angle(rotations)
    return torch.cat([axis, angle[..., None]], dim=-1)


def _from_axis_angle(raw: torch.Tensor) -> torch.Tensor:
    return so3.rotvec_to_matrix(torch.nn.functional.normalize(raw[..., :3], dim=-1, eps=1e-8) * raw[..., 3:])


def _nonzero(q: torch.Tensor) -> torch.Tensor:
    """A tiny offset on w where a predicted quaternion is exactly zero (decodes to identity)."""
    zero = (q.norm(dim=-1, keepdim=True) < 1e-12).to(q.dtype)
    return zero * torch.nn.functional.pad(torch.ones_like(q[..., :1]), (0, q.shape[-1] - 1))


# name: (k, target of rotations (..., 3, 3) → (..., k), decoding of raw (..., k) → (..., 3, 3))
_PARAMETRIZATIONS = {
    "euler": (3, matrix_to_zyz, lambda raw: zyz_to_matrix(raw[..., 0], raw[..., 1], raw[..., 2])),
    "quaternion": (4, so3.matrix_to_quaternion, lambda raw: so3.quaternion_to_matrix(raw + _nonzero(raw))),
    "axis_angle": (4, _axis_angle, _from_axis_angle),
    "rotmat": (9, lambda r: r.flatten(-2), lambda raw: so3.project_to_so3(raw.reshape(*raw.shape[:-1], 3, 3))),
    "rot6d": (6, so3.matrix_to_rot6d, so3.rot6d_to_matrix),
}


class PoseHead(RotationHead):
    """Maps the trunk's Ψ (B, M) to the head's raw output (B, k), with target and decoding.

    Parameters
    ----------
    name : str
        One of :data:`HEADS`.
    lmax : int
        Degree of Ψ.

    Notes
    -----
    Targets and decodings are in the network's frame (:mod:`equipose.data.label_frame`). The
    Wigner head's Ψ is read out by the :class:`equipose.so3.Readout` passed to
    :meth:`rotations` and is the only parametrization with a density (the softmax of its grid
    scores, the paper's after image2sphere).
    """

    def __init__(self, name: str, lmax: int):
        super().__init__()
        if name not in HEADS:
            raise ValueError(f"`head` must be one of {HEADS}, got {name!r}.")
        self.name, self.lmax = name, lmax
        m = so3.wigner_dim(lmax)
        self.out_dim = m if name == "wigner" else _PARAMETRIZATIONS[name][0]
        self.linear = None if name == "wigner" else nn.Linear(m, self.out_dim)

    @property
    def has_density(self) -> bool:
        """True for the Wigner head alone."""
        return self.name == "wigner"

    @property
    def default_loss(self) -> str:
        return "mse"

    def forward(self, psi: torch.Tensor) -> torch.Tensor:
        return psi if self.linear is None else self.linear(psi)

    def target(self, rotations: torch.Tensor) -> torch.Tensor:
        """Regression target (..., k) of rotations (..., 3, 3)."""
        if self.name == "wigner":
            return so3.flat_wigner(rotations, self.lmax)
        return _PARAMETRIZATIONS[self.name][1](rotations)

    def to_rotation(self, raw: torch.Tensor) -> torch.Tensor:
        """Decode raw outputs (B, k) to rotations (B, 3, 3), differentiably; the ``wigner`` head's
        Ψ needs a grid readout instead (:meth:`rotations`)."""
        if self.name == "wigner":
            raise ValueError("the wigner head's output is read out on an SO(3) grid: use PoseHead.rotations(raw, readout) "
                             "with an equipose.so3.Readout (PoseModule.predict_rotations), not PoseHead.to_rotation.")
        return _PARAMETRIZATIONS[self.name][2](raw)

    def rotations(self, raw: torch.Tensor, readout: so3.Readout | None = None) -> torch.Tensor:
        """Rotations (B, 3, 3), network frame: the Wigner head's ``readout(Ψ)`` argmax (a
        :class:`~equipose.so3.Readout` is required), the other heads' decoding (``readout``
        unused)."""
        if self.name != "wigner":
            return self.to_rotation(raw)
        if readout is None:
            raise ValueError("the wigner head's Ψ is read out on an SO(3) grid: pass an equipose.so3.Readout.")
        return readout(raw)[0]

    def distribution(self, raw: torch.Tensor, level: int) -> torch.Tensor:
        """Softmax of the Wigner scores ``⟨Ψ, flat_wigner(g)⟩`` over the level's grid (B, N)."""
        if not self.has_density:
            raise self.no_density_error("a distribution")
        return so3.grid_probabilities(raw, level)

    def log_likelihood(self, raw: torch.Tensor, rotations: torch.Tensor, level: int,
                       n_equiv: torch.Tensor | None = None) -> torch.Tensor:
        """IPDF's log-likelihood of the grid cell of ``level`` nearest to each rotation
        (:func:`equipose.so3.log_likelihood`)."""
        if not self.has_density:
            raise self.no_density_error("a log-likelihood")
        return so3.log_likelihood(raw, rotations, level, n_equiv=n_equiv)
