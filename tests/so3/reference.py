"""Independent references for the SO(3) tests: e3nn's Wigner-D, built in float64."""

import contextlib
import math

import torch
from e3nn import o3


@contextlib.contextmanager
def default_dtype(dtype):
    previous = torch.get_default_dtype()
    torch.set_default_dtype(dtype)
    try:
        yield
    finally:
        torch.set_default_dtype(previous)


def e3nn_flat_wigner(alpha, beta, gamma, lmax):
    """concat_l √(2l+1) · o3.wigner_D(l, α, β, γ) flattened, with e3nn's generators in float64."""
    with default_dtype(torch.float64):
        a, b, g = (torch.as_tensor(x, dtype=torch.float64) for x in (alpha, beta, gamma))
        return torch.cat(
            [math.sqrt(2 * l + 1) * o3.wigner_D(l, a, b, g).flatten(-2) for l in range(lmax + 1)], dim=-1
        )


def edge_angles():
    """Euler angles (Y-X-Y) of the identity, of gimbal poses and of rotations near them."""
    pairs = [
        (0.0, 0.0, 0.0),  # identity
        (0.3, 0.0, -1.1),  # β = 0
        (0.7, math.pi, 0.2),  # β = π
        (-2.0, 1e-9, 1.0),  # near β = 0
        (1.0, 1e-5, 2.5),
        (2.5, math.pi - 1e-9, -0.4),  # near β = π
        (-0.5, math.pi - 1e-5, 3.0),
        (math.pi, math.pi / 2, -math.pi),
    ]
    a, b, g = zip(*pairs)
    return (torch.tensor(x, dtype=torch.float64) for x in (a, b, g))


def pairwise_geodesic(r1, r2):
    """(N1, N2) rotation angles between two sets of rotations, through one matrix product
    (``tr(R₁ R₂ᵀ) = ⟨vec R₁, vec R₂⟩``); arccos is accurate enough away from 0."""
    cos = (r1.reshape(-1, 9) @ r2.reshape(-1, 9).T - 1) / 2
    return torch.arccos(cos.clamp(-1, 1))
