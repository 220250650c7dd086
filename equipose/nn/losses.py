"""Training losses: Wigner-D regression (the paper), distribution, joint, and parametrization.

Every loss returns a :class:`LossOutput`: the scalar ``loss`` (mean over the batch), the
``per_sample`` values (B,), and named ``terms`` for logging.

Wigner regression (:class:`WignerLoss`) — per degree l an error ``e_l`` between the blocks
Ψ̂_l and Ψ_l = √(2l+1)·D^l(R), combined as ``Σ_l w_l e_l``:

- ``kind``: ``mse`` (mean squared error over the block), ``l1`` (mean absolute), ``huber``
  (mean Huber, ``delta``), ``cosine`` (``1 − cos∠(Ψ̂_l, Ψ_l)`` of the flattened blocks), or
  ``geodesic`` — the angle ``∠(Ψ̂_l, Ψ_l) = 2 atan2(|â − b̂|, |â + b̂|)`` between the
  flattened blocks (â, b̂ their unit vectors), i.e. the geodesic distance on the unit sphere
  of (2l+1)²-vectors. The paper
  names a per-degree "geodesic" loss without defining it; this is the definition used here.
- ``weights``: ``uniform`` — ``w_l = (2l+1)² / M``, so that mse is the plain MSE over all M
  numbers (the paper's Σ(Ψ̂ − Ψ)² up to the constant M); ``per_degree`` — ``w_l = 1/(L+1)``,
  each degree's mean error counts equally; or an explicit list of L+1 weights.

Symmetric objects: with a set of K equivalent ground truths (B, K, 3, 3), regression losses take
the **minimum over the set** per sample; the distribution loss puts the target mass on the grid
points nearest to all of them.

Distribution (:class:`DistributionLoss`, image2sphere / IPDF): logits ``Ψ̂ · flat_wigner(g)``
over an SO(3) HEALPix training grid (level 3 by default, 36 864 rotations, or a random subset of
``subset`` points plus the targets per step), cross-entropy against the grid point nearest the
ground truth (``−log Σ_{targets} p``).

Joint (:class:`JointLoss`): Wigner regression + λ · distribution.

Parametrization (:class:`ParametrizationLoss`): MSE between a non-Wigner head's raw output and
its target (the paper's ablation), or ``geodesic``: the rotation angle between the decoded
rotation and the ground truth.

Negative log-likelihood (``nll``, :class:`DensityNLLLoss`) of the peers' density heads
(:mod:`equipose.nn.density_heads`): matrix Fisher and rotation Laplace with their exact
normalisers; IPDF with its training estimate — the softmax of the scores over the ground truth
and ``samples`` uniformly random rotations, drawn afresh each step, as density
``softmax · (samples + 1) / π²``. With a set of equivalent ground truths: the mean over the set
(the SYMSOL training target of IPDF and of both matrix densities' papers is one rotation; the
mean keeps every equivalent one likely).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch
from torch import nn

from equipose import so3

from .density_heads import DENSITY_HEADS
from .heads import PoseHead

__all__ = ["LossOutput", "WignerLoss", "DistributionLoss", "JointLoss", "ParametrizationLoss", "DensityNLLLoss",
           "LOSSES", "build_loss"]

WIGNER_KINDS = ("mse", "l1", "huber", "cosine", "geodesic")
LOSSES = WIGNER_KINDS + ("dist", "joint", "nll")


@dataclass
class LossOutput:
    """A loss value with its per-sample values (B,) and named terms (scalars) for logging."""

    loss: torch.Tensor
    per_sample: torch.Tensor
    terms: dict = field(default_factory=dict)


def _with_set(rotations: torch.Tensor) -> torch.Tensor:
    """(B, 3, 3) → (B, 1, 3, 3); (B, K, 3, 3) unchanged."""
    if rotations.dim() == 3:
        return rotations[:, None]
    if rotations.dim() == 4:
        return rotations
    raise ValueError(f"`rotations` must have shape (B, 3, 3) or (B, K, 3, 3), got {tuple(rotations.shape)}.")


def _check_batch(pred: torch.Tensor, rotations: torch.Tensor, width: int, name: str) -> None:
    if pred.dim() != 2 or pred.shape[1] != width:
        raise ValueError(f"`{name}` must have shape (B, {width}), got {tuple(pred.shape)}.")
    if rotations.shape[0] != pred.shape[0]:
        raise ValueError(f"`rotations` has batch {rotations.shape[0]} but `{name}` has {pred.shape[0]}.")


class WignerLoss(nn.Module):
    """Per-degree regression of Ψ̂ (B, M) against ``flat_wigner(R)``; see the module docstring.

    Parameters
    ----------
    lmax : int
    kind : {"mse", "l1", "huber", "cosine", "geodesic"}
    weights : "uniform", "per_degree" or a sequence of lmax+1 floats
    delta : float
        Huber threshold.
    """

    def __init__(self, lmax: int, kind: str = "mse", weights="uniform", delta: float = 1.0):
        super().__init__()
        if kind not in WIGNER_KINDS:
            raise ValueError(f"`kind` must be one of {WIGNER_KINDS}, got {kind!r}.")
        m = so3.wigner_dim(lmax)
        if isinstance(weights, str):
            if weights == "uniform":
                w = [(2 * l + 1) ** 2 / m for l in range(lmax + 1)]
            elif weights == "per_degree":
                w = [1.0 / (lmax + 1)] * (lmax + 1)
            else:
                raise ValueError(f"`weights` must be 'uniform', 'per_degree' or a list of {lmax + 1} floats, got {weights!r}.")
        else:
            w = [float(x) for x in weights]
            if len(w) != lmax + 1:
                raise ValueError(f"`weights` must have lmax+1 = {lmax + 1} entries, got {len(w)}.")
        self.register_buffer("weights", torch.tensor(w))
        self.lmax, self.kind, self.delta = lmax, kind, delta
        self.sizes = [(2 * l + 1) ** 2 for l in range(lmax + 1)]

    def per_degree(self, pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Errors e_l, shape (..., L+1), between flat vectors of shape (..., M)."""
        out = []
        for p, t in zip(torch.split(pred, self.sizes, -1), torch.split(target, self.sizes, -1)):
            if self.kind == "mse":
                out.append((p - t).pow(2).mean(-1))
            elif self.kind == "l1":
                out.append((p - t).abs().mean(-1))
            elif self.kind == "huber":
                out.append(nn.functional.huber_loss(p, t, reduction="none", delta=self.delta).mean(-1))
            else:
                pu = p / p.norm(dim=-1, keepdim=True).clamp_min(1e-12)
                tu = t / t.norm(dim=-1, keepdim=True).clamp_min(1e-12)
                if self.kind == "cosine":
                    out.append(1 - (pu * tu).sum(-1))
                else:  # angle between the blocks, 2·atan2(|â − b̂|, |â + b̂|): accurate at 0 and π
                    out.append(2 * torch.atan2((pu - tu).norm(dim=-1), (pu + tu).norm(dim=-1)))
        return torch.stack(out, -1)

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor) -> LossOutput:
        _check_batch(pred, rotations, so3.wigner_dim(self.lmax), "pred")
        rots = _with_set(rotations)
        target = so3.flat_wigner(rots, self.lmax).to(pred.dtype)  # (B, K, M)
        e = self.per_degree(pred[:, None], target)  # (B, K, L+1)
        per_set = (e * self.weights.to(e.dtype)).sum(-1)  # (B, K)
        per_sample, best = per_set.min(dim=1)
        e_best = e.gather(1, best[:, None, None].expand(-1, 1, e.shape[-1]))[:, 0]
        terms = {f"{self.kind}_l{l}": e_best[:, l].mean().detach() for l in range(self.lmax + 1)}
        return LossOutput(per_sample.mean(), per_sample, terms)


class DistributionLoss(nn.Module):
    """Cross-entropy over an SO(3) HEALPix grid against the grid point(s) nearest the truth.

    Parameters
    ----------
    lmax : int
    level : int
        Training grid level (default 3: 36 864 rotations).
    subset : int, optional
        Score a random subset of this many grid points (plus the targets) per step.
    """

    def __init__(self, lmax: int, level: int = 3, subset: int | None = None):
        super().__init__()
        a, b, g = so3.so3_healpix_angles(level, dtype=torch.float64)
        self.register_buffer("grid_wigner", so3.flat_wigner_from_angles(a, b, g, lmax).float().contiguous(), persistent=False)
        self.lmax, self.level, self.subset = lmax, level, subset

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor) -> LossOutput:
        _check_batch(pred, rotations, so3.wigner_dim(self.lmax), "pred")
        rots = _with_set(rotations)
        target = so3.so3_healpix_nearest(rots.detach(), self.level).to(pred.device)  # (B, K)
        n = self.grid_wigner.shape[0]
        if self.subset is not None and self.subset < n:
            cand = torch.randperm(n, device=pred.device)[: self.subset]
            cand = torch.cat([cand[None].expand(pred.shape[0], -1), target], dim=1)  # (B, S + K)
            logits = torch.einsum("bm,bsm->bs", pred, self.grid_wigner.to(pred.dtype)[cand])
            is_target = torch.zeros_like(logits, dtype=torch.bool)
            is_target[:, self.subset :] = True
            # a target drawn in the subset too must not count twice in the normaliser
            dup = (cand[:, : self.subset, None] == target[:, None, :]).any(-1)
            logits_norm = logits.masked_fill(torch.cat([dup, torch.zeros_like(target, dtype=torch.bool)], 1), -torch.inf)
            log_z = torch.logsumexp(logits_norm, dim=1)
            t_logits = logits[:, self.subset :]
        else:
            logits = pred @ self.grid_wigner.to(pred.dtype).T  # (B, N)
            log_z = torch.logsumexp(logits, dim=1)
            t_logits = logits.gather(1, target)
        # equivalent ground truths that share a grid point count once: keep the first of each
        same = target[:, :, None] == target[:, None, :]  # (B, K, K)
        first = ~torch.triu(same, diagonal=1).any(1)
        log_p = torch.logsumexp(t_logits.masked_fill(~first, -torch.inf), dim=1) - log_z
        per_sample = -log_p
        return LossOutput(per_sample.mean(), per_sample, {"dist": per_sample.mean().detach()})


class JointLoss(nn.Module):
    """``WignerLoss + weight · DistributionLoss``."""

    def __init__(self, wigner: WignerLoss, dist: DistributionLoss, weight: float = 1.0):
        super().__init__()
        self.wigner, self.dist, self.weight = wigner, dist, weight

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor) -> LossOutput:
        w, d = self.wigner(pred, rotations), self.dist(pred, rotations)
        per_sample = w.per_sample + self.weight * d.per_sample
        return LossOutput(per_sample.mean(), per_sample, {**w.terms, **d.terms, "wigner": w.loss.detach()})


class ParametrizationLoss(nn.Module):
    """Loss of a non-Wigner head: ``mse`` on its target or ``geodesic`` on its decoding."""

    def __init__(self, head: PoseHead, kind: str = "mse"):
        super().__init__()
        if head.name == "wigner":
            raise ValueError("ParametrizationLoss is for the non-Wigner heads; use WignerLoss for head='wigner'.")
        if kind not in ("mse", "geodesic"):
            raise ValueError(f"`kind` must be 'mse' or 'geodesic' for head {head.name!r}, got {kind!r}.")
        self.head, self.kind = head, kind

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor) -> LossOutput:
        _check_batch(pred, rotations, self.head.out_dim, "pred")
        rots = _with_set(rotations)
        if self.kind == "mse":
            per_set = (pred[:, None] - self.head.target(rots).to(pred.dtype)).pow(2).mean(-1)
        else:
            per_set = so3.geodesic_distance(self.head.to_rotation(pred)[:, None], rots.to(pred.dtype), check=False)
        per_sample = per_set.min(dim=1).values
        return LossOutput(per_sample.mean(), per_sample, {self.kind: per_sample.mean().detach()})


class DensityNLLLoss(nn.Module):
    """``−log p(R)`` of a density head (IPDF, matrix Fisher, rotation Laplace); see the module
    docstring.

    Parameters
    ----------
    head : nn.Module
        An :class:`~equipose.nn.density_heads.IPDFHead` or
        :class:`~equipose.nn.density_heads.MatrixDensityHead`.
    samples : int
        IPDF: random rotations per image and step beside the ground truth.
    """

    def __init__(self, head: nn.Module, samples: int = 4096):
        super().__init__()
        if getattr(head, "name", None) not in DENSITY_HEADS:
            raise ValueError(f"loss=nll is the loss of the density heads {DENSITY_HEADS}; head "
                             f"{getattr(head, 'name', head)!r} needs its own loss.")
        if samples < 1:
            raise ValueError(f"`samples` must be ≥ 1, got {samples}.")
        self.head, self.samples = head, int(samples)

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor) -> LossOutput:
        _check_batch(pred, rotations, self.head.out_dim, "pred")
        if not torch.isfinite(pred).all():
            raise ValueError(f"the {self.head.name!r} head's output is non-finite: training diverged (lower "
                             f"optimizer.lr or set trainer.gradient_clip_val).")
        rots = _with_set(rotations).to(pred.dtype)  # (B, K, 3, 3)
        if self.head.name == "ipdf":
            b, k = rots.shape[:2]
            noise = so3.random_rotations(b * self.samples, dtype=pred.dtype, device=pred.device).reshape(b, self.samples, 3, 3)
            scores = self.head.score(pred, torch.cat([rots, noise], dim=1))  # (B, K + S)
            truth, others = scores[:, :k], scores[:, k:]
            log_z = torch.logsumexp(torch.cat([truth[:, :, None], others[:, None].expand(-1, k, -1)], 2), dim=2)  # (B, K)
            log_p = truth - log_z + math.log((self.samples + 1) / math.pi**2)
        else:
            log_p = self.head.log_density(pred, rots)  # (B, K)
        per_sample = -log_p.mean(dim=1)
        return LossOutput(per_sample.mean(), per_sample, {"nll": per_sample.mean().detach()})


def build_loss(name: str, head: nn.Module, *, weights="uniform", delta: float = 1.0, level: int = 3,
               subset: int | None = None, dist_weight: float = 1.0, samples: int = 4096) -> nn.Module:
    """A loss by name for a head (configs): Wigner kinds, ``dist``, ``joint``; for the other
    heads ``mse`` or ``geodesic`` (:class:`ParametrizationLoss`); ``nll`` for the density heads
    (:class:`DensityNLLLoss`)."""
    if head.name in DENSITY_HEADS:
        if name != "nll":
            raise ValueError(f"the {head.name!r} head is trained by its negative log-likelihood: use loss=nll "
                             f"(or method={head.name}), not loss={name!r}.")
        return DensityNLLLoss(head, samples)
    if name == "nll":
        raise ValueError(f"loss=nll is for the density heads {DENSITY_HEADS}; head {head.name!r} has no density "
                         f"(the Wigner head's distribution loss is loss=dist).")
    if head.name != "wigner":
        return ParametrizationLoss(head, name)
    if name in WIGNER_KINDS:
        return WignerLoss(head.lmax, name, weights, delta)
    if name == "dist":
        return DistributionLoss(head.lmax, level, subset)
    if name == "joint":
        return JointLoss(WignerLoss(head.lmax, "mse", weights, delta), DistributionLoss(head.lmax, level, subset), dist_weight)
    raise ValueError(f"`loss` must be one of {LOSSES}, got {name!r}.")
