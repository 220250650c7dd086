"""Argument validation shared by :mod:`equipose.so3`.

Every public function of the SO(3) core validates its inputs with these helpers so that bad
input fails early with a :class:`ValueError` that names the offending argument, instead of a
shape error deep inside a batched matmul or silently wrong numbers.
"""

from __future__ import annotations

import torch

MAX_HEALPIX_LEVEL = 7  # the finest level a coarse-to-fine search reaches (151 M rotations, 0.47°)
MAX_GRID_LEVEL = 6  # the finest level whose every rotation is materialised (18.9 M rotations: 680 MB as matrices)
"""Highest HEALPix recursion level the SO(3) grids support (18 874 368 rotations)."""


def check_tensor(x: torch.Tensor, name: str, trailing: tuple[int, ...] | None = None) -> None:
    """Check that ``x`` is a floating tensor with the given trailing shape and finite values."""
    if not isinstance(x, torch.Tensor):
        raise ValueError(f"`{name}` must be a torch.Tensor, got {type(x).__name__}.")
    if not x.is_floating_point():
        raise ValueError(f"`{name}` must be a floating-point tensor (float32 or float64), got {x.dtype}.")
    if trailing is not None:
        n = len(trailing)
        if x.dim() < n or tuple(x.shape[x.dim() - n :]) != tuple(trailing):
            want = "(..., " + ", ".join(str(t) for t in trailing) + ")"
            raise ValueError(f"`{name}` must have shape {want}, got {tuple(x.shape)}.")
    if not bool(torch.isfinite(x).all()):
        raise ValueError(f"`{name}` contains non-finite values (NaN or inf).")


def check_rotations(rotations: torch.Tensor, name: str = "rotations", atol: float | None = None) -> None:
    """Check that ``rotations`` is a finite (..., 3, 3) tensor of matrices in SO(3).

    Parameters
    ----------
    rotations : torch.Tensor
        Tensor of shape (..., 3, 3).
    name : str
        Argument name used in the error message.
    atol : float, optional
        Largest accepted entry of ``|R Rᵀ - I|`` and of ``|det R - 1|``. Defaults to 1e-3 for
        float32 (and lower precisions) and 1e-6 for float64. Use
        :func:`equipose.so3.project_to_so3` first for matrices that are only close to SO(3).
    """
    check_tensor(rotations, name, (3, 3))
    if rotations.dtype in (torch.float16, torch.bfloat16):
        raise ValueError(f"`{name}` is {rotations.dtype}; rotations need float32 or float64 here "
                         f"(convert with .float()).")
    if rotations.numel() == 0:
        return
    if atol is None:
        atol = 1e-6 if rotations.dtype == torch.float64 else 1e-3
    r = rotations.detach()
    eye = torch.eye(3, dtype=r.dtype, device=r.device)
    ortho = (r @ r.transpose(-1, -2) - eye).abs().amax()
    det = (torch.linalg.det(r) - 1).abs().amax()
    worst = float(torch.maximum(ortho, det))
    if worst > atol:
        raise ValueError(
            f"`{name}` must hold rotation matrices (orthogonal, det = +1): the largest deviation is "
            f"{worst:.3g} > atol={atol:g}. Project arbitrary matrices with equipose.so3.project_to_so3."
        )


def check_lmax(lmax: int, name: str = "lmax") -> int:
    """Check that ``lmax`` is a non-negative integer and return it as ``int``."""
    if isinstance(lmax, bool) or not hasattr(lmax, "__index__"):
        raise ValueError(f"`{name}` must be a non-negative integer, got {lmax!r}.")
    lmax = int(lmax)
    if lmax < 0:
        raise ValueError(f"`{name}` must be a non-negative integer, got {lmax}.")
    return lmax


def check_level(level: int, name: str = "level", low: int = 0, high: int = MAX_HEALPIX_LEVEL) -> int:
    """Check that a HEALPix recursion level lies in ``low..high`` and return it as ``int``."""
    if isinstance(level, bool) or not hasattr(level, "__index__"):
        raise ValueError(f"`{name}` must be an integer HEALPix level in {low}..{high}, got {level!r}.")
    level = int(level)
    if not low <= level <= high:
        raise ValueError(f"`{name}` must be an integer HEALPix level in {low}..{high}, got {level}.")
    return level


def check_positive_int(value: int, name: str) -> int:
    """Check that ``value`` is a positive integer and return it as ``int``."""
    if isinstance(value, bool) or not hasattr(value, "__index__") or int(value) < 1:
        raise ValueError(f"`{name}` must be a positive integer, got {value!r}.")
    return int(value)
