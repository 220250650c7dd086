"""Rotation representations and their conversions.

Conventions (shared by the whole package)
-----------------------------------------
- Rotation matrices act on column vectors: ``x' = R @ x``; shape (..., 3, 3).
- Quaternions are **scalar-first**, ``q = (w, x, y, z)`` with ``w = cos(θ/2)``; shape (..., 4).
  Conversions to quaternions return the canonical sign ``w ≥ 0``.
- Euler angles, e3nn convention (the default of the package): **Y-X-Y**,
  ``R = R_y(α) R_x(β) R_y(γ)``, with α, γ ∈ (-π, π] and β ∈ [0, π]. This is the convention of
  ``e3nn.o3.angles_to_matrix`` and of the Wigner-D matrices in :mod:`equipose.so3.wigner`.
- Euler angles as the paper writes them: **Z-Y-Z**, ``R = R_z(α) R_y(β) R_z(γ)`` (intrinsic).
- Axis-angle: a unit axis (..., 3) and an angle (...) in [0, π]; the rotation vector is their
  product (..., 3).
- 6D (Zhou et al., CVPR 2019): the first two **columns** of R, concatenated, shape (..., 6);
  decoded by Gram-Schmidt.

All functions are batched over leading dimensions, work in float32 and float64 on any device,
and are differentiable where the representation is smooth.
"""

from __future__ import annotations

import roma
import torch
from e3nn import o3

from ._checks import check_rotations, check_tensor

__all__ = [
    "quaternion_to_matrix",
    "matrix_to_quaternion",
    "angles_to_matrix",
    "matrix_to_angles",
    "euler_zyz_to_matrix",
    "matrix_to_euler_zyz",
    "axis_angle_to_matrix",
    "matrix_to_axis_angle",
    "rotvec_to_matrix",
    "matrix_to_rotvec",
    "rot6d_to_matrix",
    "matrix_to_rot6d",
    "random_rotations",
    "geodesic_distance",
    "project_to_so3",
]


def quaternion_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """Unit quaternion, **scalar-first** ``(w, x, y, z)``, to rotation matrix.

    Parameters
    ----------
    q : torch.Tensor
        Shape (..., 4). Normalised here; ``q`` and ``-q`` give the same rotation.

    Returns
    -------
    torch.Tensor
        Rotation matrices, shape (..., 3, 3).
    """
    check_tensor(q, "q", (4,))
    norm = q.norm(dim=-1, keepdim=True)
    if q.numel() and float(norm.amin()) < 1e-12:
        raise ValueError("`q` contains a zero quaternion, which is not a rotation.")
    return roma.unitquat_to_rotmat(roma.quat_wxyz_to_xyzw(q / norm))


def matrix_to_quaternion(rotations: torch.Tensor) -> torch.Tensor:
    """Rotation matrix to unit quaternion, **scalar-first** ``(w, x, y, z)`` with ``w ≥ 0``.

    Uses Markley's variant of Shepperd's method (through roma), accurate at every angle.

    Parameters
    ----------
    rotations : torch.Tensor
        Shape (..., 3, 3).

    Returns
    -------
    torch.Tensor
        Shape (..., 4).
    """
    check_rotations(rotations)
    q = roma.quat_xyzw_to_wxyz(roma.rotmat_to_unitquat(rotations))
    return torch.where(q[..., :1] < 0, -q, q)


def angles_to_matrix(alpha: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
    """e3nn Y-X-Y Euler angles to rotation matrix: ``R = R_y(α) R_x(β) R_y(γ)``.

    Wraps :func:`e3nn.o3.angles_to_matrix`.

    Parameters
    ----------
    alpha, beta, gamma : torch.Tensor
        Broadcastable tensors of shape (...), radians.

    Returns
    -------
    torch.Tensor
        Shape (..., 3, 3).
    """
    for name, a in (("alpha", alpha), ("beta", beta), ("gamma", gamma)):
        check_tensor(a, name)
    return o3.angles_to_matrix(alpha, beta, gamma)


def _angles_to_matrix(alpha: torch.Tensor, beta: torch.Tensor, gamma: torch.Tensor) -> torch.Tensor:
    """:func:`angles_to_matrix` of same-shape tensors in closed form, unchecked (hot paths)::

        R_y(α) R_x(β) R_y(γ) = [[ca cg − sa cb sg,  sa sb,  ca sg + sa cb cg],
                                [sb sg,             cb,     −sb cg          ],
                                [−sa cg − ca cb sg, ca sb,  ca cb cg − sa sg]]
    """
    ca, sa, cb, sb, cg, sg = torch.cos(alpha), torch.sin(alpha), torch.cos(beta), torch.sin(beta), torch.cos(gamma), torch.sin(gamma)
    entries = [ca * cg - sa * cb * sg, sa * sb, ca * sg + sa * cb * cg,
               sb * sg, cb, -sb * cg,
               -sa * cg - ca * cb * sg, ca * sb, ca * cb * cg - sa * sg]
    return torch.stack(entries, dim=-1).reshape(*alpha.shape, 3, 3)


def matrix_to_angles(rotations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Rotation matrix to e3nn Y-X-Y Euler angles ``(α, β, γ)``, ``R = R_y(α) R_x(β) R_y(γ)``.

    Same convention as :func:`e3nn.o3.matrix_to_angles`, computed without ``acos``: β is
    ``atan2(ρ, R₁₁)`` with ``ρ = |(R₀₁, R₂₁)|``, α from the image of the y axis, and γ from the
    residual after removing ``R_y(α)``, so that the three angles reproduce R to machine
    precision even at and near the gimbal poses β = 0 and β = π (where e3nn's ``acos`` loses
    half the digits). At β ∈ {0, π} exactly, α = 0 and γ carries the whole rotation about y.

    Parameters
    ----------
    rotations : torch.Tensor
        Shape (..., 3, 3).

    Returns
    -------
    alpha, beta, gamma : torch.Tensor
        Each of shape (...); α, γ ∈ (-π, π], β ∈ [0, π].
    """
    check_rotations(rotations)
    return _matrix_to_angles(rotations)


def _matrix_to_angles(r: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    # R e_y = (sin β sin α, cos β, sin β cos α)
    x, y, z = r[..., 0, 1], r[..., 1, 1], r[..., 2, 1]
    alpha = torch.atan2(x, z)
    beta = torch.atan2(torch.hypot(x, z), y)
    # first row of R_y(α)ᵀ R = (cos α R₀ⱼ − sin α R₂ⱼ)ⱼ = first row of R_x(β) R_y(γ) = (cos γ, 0, sin γ)
    ca, sa = torch.cos(alpha), torch.sin(alpha)
    gamma = torch.atan2(ca * r[..., 0, 2] - sa * r[..., 2, 2], ca * r[..., 0, 0] - sa * r[..., 2, 0])
    return alpha, beta, gamma


def euler_zyz_to_matrix(angles: torch.Tensor) -> torch.Tensor:
    """Intrinsic Z-Y-Z Euler angles (the paper's convention) to matrix: ``R_z(α) R_y(β) R_z(γ)``.

    Parameters
    ----------
    angles : torch.Tensor
        Shape (..., 3), ``(α, β, γ)`` in radians.

    Returns
    -------
    torch.Tensor
        Shape (..., 3, 3).
    """
    check_tensor(angles, "angles", (3,))
    return roma.euler_to_rotmat("ZYZ", angles)


def matrix_to_euler_zyz(rotations: torch.Tensor) -> torch.Tensor:
    """Rotation matrix to intrinsic Z-Y-Z Euler angles ``(α, β, γ)``, shape (..., 3), radians.

    β ∈ [0, π]; α, γ ∈ (-π, π]. At gimbal lock (β ∈ {0, π}) γ is set to 0.
    """
    check_rotations(rotations)
    return roma.rotmat_to_euler("ZYZ", rotations)


def rotvec_to_matrix(rotvec: torch.Tensor) -> torch.Tensor:
    """Rotation vector (axis × angle, radians), shape (..., 3), to matrix (..., 3, 3)."""
    check_tensor(rotvec, "rotvec", (3,))
    return roma.rotvec_to_rotmat(rotvec)


def matrix_to_rotvec(rotations: torch.Tensor) -> torch.Tensor:
    """Rotation matrix (..., 3, 3) to rotation vector (..., 3) with angle in [0, π]."""
    check_rotations(rotations)
    return roma.rotmat_to_rotvec(rotations)


def axis_angle_to_matrix(axis: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Axis (..., 3, normalised here) and angle (..., radians) to rotation matrix (..., 3, 3)."""
    check_tensor(axis, "axis", (3,))
    check_tensor(angle, "angle")
    norm = axis.norm(dim=-1, keepdim=True)
    if axis.numel() and float(norm.amin()) < 1e-12:
        raise ValueError("`axis` contains a zero vector; an axis must have non-zero length.")
    return rotvec_to_matrix(axis / norm * angle[..., None])


def matrix_to_axis_angle(rotations: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Rotation matrix (..., 3, 3) to unit axis (..., 3) and angle (...) in [0, π].

    For the identity (angle 0) the axis is arbitrary; (0, 1, 0) is returned.
    """
    rotvec = matrix_to_rotvec(rotations)
    angle = rotvec.norm(dim=-1)
    default = torch.tensor([0.0, 1.0, 0.0], dtype=rotvec.dtype, device=rotvec.device)
    small = angle[..., None] < 1e-12
    axis = torch.where(small, default.expand_as(rotvec), rotvec / angle.clamp_min(1e-12)[..., None])
    return axis, angle


def matrix_to_rot6d(rotations: torch.Tensor) -> torch.Tensor:
    """Rotation matrix (..., 3, 3) to the 6D representation of Zhou et al.: the first two
    columns, concatenated, shape (..., 6) = ``(R₀₀, R₁₀, R₂₀, R₀₁, R₁₁, R₂₁)``."""
    check_tensor(rotations, "rotations", (3, 3))
    return rotations[..., :, :2].transpose(-1, -2).reshape(*rotations.shape[:-2], 6)


def rot6d_to_matrix(x: torch.Tensor) -> torch.Tensor:
    """6D representation (..., 6) to rotation matrix (..., 3, 3) by Gram-Schmidt (Zhou et al.).

    The first three numbers give the direction of the first column, the last three the plane
    of the first two columns; the third column is their cross product. Differentiable.
    """
    check_tensor(x, "x", (6,))
    a, b = x[..., :3], x[..., 3:]
    na = a.norm(dim=-1)
    rejection = (b - (b * a).sum(-1, keepdim=True) / na.clamp_min(1e-30)[..., None] ** 2 * a).norm(dim=-1)  # b ⟂ a
    scale = torch.maximum(na, b.norm(dim=-1)).clamp_min(1e-30)
    bad = (na <= 1e-8 * scale.clamp_min(1.0)) | (rejection <= 1e-6 * scale)
    if bool(bad.any()):
        i = int(torch.nonzero(bad.flatten())[0])
        raise ValueError(f"`x` holds a degenerate 6D rotation at flat index {i} ({x.reshape(-1, 6)[i].tolist()}): its "
                         f"two vectors are zero or parallel, so they span no plane.")
    cols = x.reshape(*x.shape[:-1], 2, 3).transpose(-1, -2)
    return roma.special_gramschmidt(cols, epsilon=1e-12)


def random_rotations(
    n: int | tuple[int, ...] = (),
    *,
    dtype: torch.dtype = torch.float32,
    device: torch.device | str | None = None,
    generator: torch.Generator | None = None,
) -> torch.Tensor:
    """Rotations drawn uniformly (Haar measure) from SO(3).

    Normalised Gaussian quaternions, which are uniform on S³ and hence Haar-distributed.

    Parameters
    ----------
    n : int or tuple of int
        Batch shape.
    generator : torch.Generator, optional
        For reproducible draws.

    Returns
    -------
    torch.Tensor
        Shape (*n, 3, 3).
    """
    shape = (n,) if isinstance(n, int) else tuple(n)
    if any(s < 0 for s in shape):
        raise ValueError(f"`n` must be a non-negative size, got {n!r}.")
    return roma.random_rotmat(shape, dtype=dtype, device=device, generator=generator)


def geodesic_distance(r1: torch.Tensor, r2: torch.Tensor, *, check: bool = True) -> torch.Tensor:
    """Geodesic (angular) distance between rotations, in radians in [0, π].

    Mathematically ``θ = arccos(clamp((tr(R₁ R₂ᵀ) − 1) / 2, −1, 1))``; computed as
    ``atan2(sin θ, cos θ)`` with ``sin θ = |vee(M − Mᵀ)| / 2`` and ``cos θ = (tr M − 1) / 2``,
    ``M = R₁ R₂ᵀ``, which keeps full precision near 0° (where ``arccos`` loses half the digits)
    and near 180°.

    Parameters
    ----------
    r1, r2 : torch.Tensor
        Broadcastable rotation matrices (..., 3, 3). float16 / bfloat16 are computed in float32
        and the result cast back.
    check : bool
        Reject inputs that are not rotations (``0.2·R`` would otherwise read as 180°); ``False``
        skips the check in inner loops whose inputs are rotations by construction.

    Returns
    -------
    torch.Tensor
        Shape (...), radians. Use ``torch.rad2deg`` for reports.
    """
    low = r1.dtype if r1.dtype in (torch.float16, torch.bfloat16) else r2.dtype if r2.dtype in (torch.float16, torch.bfloat16) else None
    if low is not None:
        return geodesic_distance(r1.float(), r2.float(), check=check).to(low)
    if check:
        check_rotations(r1, "r1")
        check_rotations(r2, "r2")
    else:
        check_tensor(r1, "r1", (3, 3))
        check_tensor(r2, "r2", (3, 3))
    m = r1 @ r2.transpose(-1, -2)
    cos = (m.diagonal(dim1=-2, dim2=-1).sum(-1) - 1) / 2
    vee = torch.stack([m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1)
    sin = vee.norm(dim=-1) / 2
    return torch.atan2(sin, cos)


def project_to_so3(matrices: torch.Tensor) -> torch.Tensor:
    """Closest rotation in Frobenius norm to each 3×3 matrix (SVD, determinant-corrected).

    ``R = U diag(1, 1, det(U Vᵀ)) Vᵀ`` for ``M = U S Vᵀ`` (special Procrustes, through roma,
    with a gradient that stays finite for degenerate singular values).

    Parameters
    ----------
    matrices : torch.Tensor
        Shape (..., 3, 3), any finite matrices.

    Returns
    -------
    torch.Tensor
        Shape (..., 3, 3), in SO(3).
    """
    check_tensor(matrices, "matrices", (3, 3))
    return roma.special_procrustes(matrices)

