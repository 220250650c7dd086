"""Training losses: Wigner-D regression (the paper), distribution, joint, and parametrization.

Every loss returns a :class:`LossOutput`: the scalar ``loss`` (mean over the batch), the
``per_sample`` values (B,), and named ``terms`` for logging.

Wigner regression (:class:`WignerLoss`) — the paper's eq. 1,
``L = Σ_l Σ_m w_l · err(Ψ̂_lm, Ψ_lm)``, a **sum** over the M coefficients of the flat vector
Ψ = concat_l √(2l+1)·D^l(R) (image2sphere's layout) and a mean over the batch:

- ``kind``: ``mse`` (err = squared difference, eq. 1 itself), ``l1`` (absolute difference),
  ``huber`` (Huber with ``delta``); or the per-degree kinds, where one error ``e_l`` per block
  counts with the block's total weight ``(2l+1)² w_l``: ``cosine`` (``1 − cos∠(Ψ̂_l, Ψ_l)``)
  and ``geodesic`` — the angle ``∠(Ψ̂_l, Ψ_l) = 2 atan2(|â − b̂|, |â + b̂|)`` between the
  flattened blocks (â, b̂ their unit vectors). The paper names a per-degree "geodesic" loss
  without defining it; this is the definition used here.
- ``weights`` (the paper's w_l, per coefficient): the paper gives no values, only their purpose,
  "normalizing the output Wigner-D matrices". Two facts decide the reading (:func:`degree_weights`):
  the readout is argmax_R ⟨Ψ̂, Ψ(R)⟩ = argmin_R ‖Ψ̂ − Ψ(R)‖², the same weight on every coefficient
  of the flat layout (‖Ψ(R)‖² = M for every R); and the √(2l+1)·D^l_mn are the orthonormal
  functions on SO(3) (Peter–Weyl), so normalising the paper's D^l target is w_l = 2l+1 on D^l,
  again one weight on every flat coefficient. ``uniform`` (the default) — ``w_l = 1``: eq. 1 is the
  plain sum over the M numbers of the flat vector, the readout's own distance, trained. The other
  readings, each a preset for the weights table (``experiment=cpu_tier sweep=weights``):
  ``paper`` — ``w_l = 1/(2l+1)²``, every degree's block normalised to the same weight (unit
  blocks; the project's default before the readout-consistent one, under this name in its earlier
  records): it trains degree l (2l+1)² times less than the readout uses it, 169× at l = 6, and at
  Ψ̂ = 0 puts 84 % of the squared gradient on the constant l = 0 coefficient;
  ``wigner_d`` — ``w_l = 1/(2l+1)``, undoing the √(2l+1) scale, so that the loss is
  Σ_l ‖D̂^l − D^l‖²_F on the orthogonal matrices themselves; ``mean`` — ``w_l = 1/M``, the mean
  over the M numbers (the early SYMSOL recipe's, which averaged where eq. 1 sums); ``per_degree``
  — ``paper / (L+1)``, the degrees' mean errors averaged; ``degree1_heavy`` (L = 6 only) —
  ``[1, 8, 4, 2, 1, 0.5, 0.25]_l / (2l+1)²``, the degree weights of the earlier CPU recipe, which
  weight one degree-1 coefficient ≈ 600× one degree-6 coefficient (docs/fidelity.md); or an
  explicit list of L+1 per-coefficient weights.
- ``weights_from`` (optional, a schedule; :func:`scheduled_weights`): eq. 1 starts from these
  weights and moves to ``weights`` over the first ``weights_ramp`` of training (geometrically per
  degree, the total Σ_l (2l+1)² w_l held at that of ``weights``). ``weights_from=paper`` with the
  default ``weights`` is the coarse-to-fine candidate: the unit blocks first (the low degrees,
  which the readings that start fast weigh most), the readout's weights from the ramp's end on.

Symmetric objects (``symmetric``): with a set of K equivalent ground truths (B, K, 3, 3) and its
sizes ``n_equiv`` (B,) (sets padded to one K per batch), ``sample`` (the default; the paper's and
image2sphere's protocol, "randomly sample one of the valid rotation labels") trains every loss on
one member of each sample's set drawn uniformly afresh at every step — the regression optimum is
then the mean of flat_wigner over the set, and the distribution spreads over it. ``set`` keeps
each loss's use of the whole set: regression and parametrization take the minimum over the set
(optimal with all mass on one equivalent), the distribution loss ``−log Σ_set p``, the NLL the
mean over the set; the padding is masked in every case.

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
``softmax · (samples + 1) / π²``. With a set of equivalent ground truths and ``symmetric="set"``:
the mean over the set's members (the SYMSOL training target of IPDF and of both matrix
densities' papers is one rotation: ``symmetric="sample"``).

Every target (flat_wigner of the labels, grid lookups, rotation checks) is computed in float32
or better outside autocast: under ``trainer.precision=bf16-mixed`` a bf16 rotation is not a
rotation to 1e-3, and a bf16 target is not the paper's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch
from torch import nn

from equipose import so3

from .density_heads import DENSITY_HEADS
from .heads import PoseHead

__all__ = ["LossOutput", "WignerLoss", "REDUCTIONS", "DistributionLoss", "JointLoss", "ParametrizationLoss", "DensityNLLLoss",
           "LOSSES", "WEIGHT_PRESETS", "SYMMETRIC_TARGETS", "degree_weights", "scheduled_weights", "sample_equivalent", "build_loss"]

WIGNER_KINDS = ("mse", "l1", "huber", "cosine", "geodesic")
LOSSES = WIGNER_KINDS + ("dist", "joint", "nll")
WEIGHT_PRESETS = ("uniform", "paper", "wigner_d", "mean", "per_degree", "degree1_heavy")
SYMMETRIC_TARGETS = ("sample", "set")
REDUCTIONS = ("batch_mean", "mean", "sum")
"""How eq. 1 is reduced to the scalar the optimizer steps on (``loss.reduction``; the learning
rate of SGD is only defined with it): ``batch_mean`` — eq. 1 (a sum over the M coefficients) per
sample, averaged over the batch; ``mean`` — the mean over batch × coefficients, PyTorch's
``MSELoss()`` (``batch_mean`` / M); ``sum`` — the sum over batch and coefficients
(``batch_mean`` × B). docs/fidelity.md measures the three under the paper's SGD 0.1."""
DEGREE1_HEAVY = (1.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25)
"""The earlier CPU recipe's weights of the per-degree *mean* errors, L = 6 (docs/fidelity.md)."""


def degree_weights(lmax: int, weights="uniform") -> list[float]:
    """The per-coefficient weights w_l (l = 0..lmax) of eq. 1 for a preset name or a list.

    The default, ``uniform`` (w_l = 1 on every coefficient of the flat layout
    Ψ = concat_l √(2l+1)·D^l(R)), is the reading the readout fixes. The readout returns
    argmax_R ⟨Ψ̂, Ψ(R)⟩ over a grid; since ‖Ψ(R)‖² = Σ_l (2l+1)·‖D^l(R)‖²_F = Σ_l (2l+1)² = M
    for every rotation (D^l is orthogonal),

        ‖Ψ̂ − Ψ(R)‖² = ‖Ψ̂‖² + M − 2⟨Ψ̂, Ψ(R)⟩,

    so the readout is argmin_R Σ_lmn (Ψ̂_lmn − Ψ_lmn(R))², every coefficient weighed the same: the
    loss that trains Ψ̂ toward Ψ(R_gt) in that distance is eq. 1 with w_l = 1. The same weights are
    the paper's "normalizing the output Wigner-D matrices" read in the orthonormal basis of
    L²(SO(3)): by Peter–Weyl the √(2l+1)·D^l_mn are orthonormal (Haar measure of mass 1), so the
    normalised D^l target is √(2l+1)·D^l, i.e. w_l = 2l+1 on D^l. Any other w_l trains a distance
    the readout does not use (``paper``: degree l (2l+1)² times less).

    Parameters
    ----------
    lmax : int
    weights : str or sequence of float
        One of :data:`WEIGHT_PRESETS` (see the module docstring for each reading) or lmax+1
        per-coefficient weights.

    Returns
    -------
    list of float, length lmax + 1
    """
    if isinstance(weights, str):
        if weights == "paper":
            return [1.0 / (2 * l + 1) ** 2 for l in range(lmax + 1)]
        if weights == "wigner_d":
            return [1.0 / (2 * l + 1) for l in range(lmax + 1)]
        if weights == "uniform":
            return [1.0] * (lmax + 1)
        if weights == "mean":
            return [1.0 / so3.wigner_dim(lmax)] * (lmax + 1)
        if weights == "per_degree":
            return [1.0 / ((lmax + 1) * (2 * l + 1) ** 2) for l in range(lmax + 1)]
        if weights == "degree1_heavy":
            if lmax != len(DEGREE1_HEAVY) - 1:
                raise ValueError(f"loss.weights=degree1_heavy is defined for lmax = {len(DEGREE1_HEAVY) - 1} only, "
                                 f"got lmax = {lmax}: give lmax + 1 = {lmax + 1} weights as a list instead.")
            return [w / (2 * l + 1) ** 2 for l, w in enumerate(DEGREE1_HEAVY)]
        raise ValueError(f"loss.weights must be one of {WEIGHT_PRESETS} or a list of lmax + 1 = {lmax + 1} "
                         f"per-coefficient weights, got {weights!r}.")
    w = [float(x) for x in weights]
    if len(w) != lmax + 1:
        raise ValueError(f"loss.weights must have lmax + 1 = {lmax + 1} entries (one per degree l = 0..{lmax}), "
                         f"got {len(w)}.")
    return w


def scheduled_weights(start, end, progress: float, ramp: float) -> torch.Tensor:
    """Per-coefficient weights w_l (L+1,) of a schedule from ``start`` to ``end`` at a point of training.

    w_l(s) = c(s) · start_l^(1−s) · end_l^s with s = min(1, progress / ramp): geometric in each
    degree, so that a degree's weight moves by the same factor per step; c(s) keeps the total
    Σ_l (2l+1)² w_l(s) at that of ``end`` (the scale of eq. 1, which SGD's learning rate assumes,
    is the final weights' throughout). ``ramp = 0`` is ``end`` from the first step.

    Parameters
    ----------
    start, end : torch.Tensor
        Positive per-coefficient weights (L+1,) (:func:`degree_weights`).
    progress : float
        Fraction of training done, in [0, 1] (global step / total steps).
    ramp : float
        Fraction of training over which the weights move, in [0, 1].

    Returns
    -------
    torch.Tensor, shape (L+1,), the dtype of ``end``
    """
    s = 1.0 if ramp <= 0 else min(1.0, max(0.0, progress) / ramp)
    if s >= 1.0:
        return end
    sizes = torch.tensor([(2 * l + 1) ** 2 for l in range(end.numel())], dtype=end.dtype, device=end.device)
    w = start.to(end.dtype) ** (1.0 - s) * end ** s
    return w * ((sizes * end).sum() / (sizes * w).sum())


def _check_symmetric(symmetric: str) -> str:
    if symmetric not in SYMMETRIC_TARGETS:
        raise ValueError(f"loss.symmetric must be one of {SYMMETRIC_TARGETS} ('sample': one equivalent rotation drawn "
                         f"per sample and step, the paper's; 'set': the whole set), got {symmetric!r}.")
    return symmetric


def _check_reduction(reduction: str) -> str:
    if reduction not in REDUCTIONS:
        raise ValueError(f"loss.reduction must be one of {REDUCTIONS} ('batch_mean': eq. 1 summed over the "
                         f"coefficients, averaged over the batch; 'mean': over batch × coefficients, PyTorch's "
                         f"MSELoss(); 'sum': over both), got {reduction!r}.")
    return reduction


def sample_equivalent(rotations: torch.Tensor, n_equiv: torch.Tensor | None = None) -> torch.Tensor:
    """One member of each sample's set of equivalent rotations, drawn uniformly.

    Parameters
    ----------
    rotations : torch.Tensor
        (B, 3, 3) single labels (returned as they are) or (B, K, 3, 3) sets.
    n_equiv : torch.Tensor, optional
        (B,) sizes of sets padded to K: row b draws among its first ``n_equiv[b]`` members.

    Returns
    -------
    torch.Tensor
        (B, 3, 3). Draws from the global torch generator of the rotations' device, so a seeded
        run draws the same members.
    """
    if rotations.dim() == 3:
        return rotations
    b, k = rotations.shape[:2]
    if k == 1:
        return rotations[:, 0]
    n = torch.full((b,), k, device=rotations.device) if n_equiv is None else n_equiv.to(rotations.device)
    idx = (torch.rand(b, device=rotations.device) * n).long().clamp_max(n - 1)
    return rotations[torch.arange(b, device=rotations.device), idx]


def _valid(rots: torch.Tensor, n_equiv: torch.Tensor | None) -> torch.Tensor | None:
    """(B, K) mask of a padded set's real members, or None when every member is real."""
    if n_equiv is None or rots.shape[1] == 1:
        return None
    return torch.arange(rots.shape[1], device=rots.device)[None] < n_equiv.to(rots.device)[:, None]


def _full_precision(device: torch.device):
    """A context that turns autocast off on ``device`` (targets and rotation checks in float32+)."""
    return torch.autocast(device_type=device.type, enabled=False)


def _float32_or_64(x: torch.Tensor) -> torch.Tensor:
    """``x`` in float32, or as it is when it is float64 (the float64 paths stay float64)."""
    return x if x.dtype in (torch.float32, torch.float64) else x.float()


class _SymmetricTargets(nn.Module):
    """The choice of target among equivalent rotations, shared by every loss (``symmetric``)."""

    def __init__(self, symmetric: str = "sample"):
        super().__init__()
        self.symmetric = _check_symmetric(symmetric)

    def targets(self, rotations: torch.Tensor, n_equiv: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor | None]:
        """(B, K', 3, 3) float32+ targets and their (B, K') validity mask (None: all valid);
        K' = 1 under ``sample``."""
        rots = _float32_or_64(rotations.detach())
        if self.symmetric == "sample":
            return sample_equivalent(rots, n_equiv)[:, None], None
        rots = _with_set(rots)
        return rots, _valid(rots, n_equiv)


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


class WignerLoss(_SymmetricTargets):
    """Eq. 1: ``Σ_l Σ_m w_l err(Ψ̂_lm, Ψ_lm)`` of Ψ̂ (B, M) against ``flat_wigner(R)`` (B, M),
    summed over the coefficients, averaged over the batch; see the module docstring.

    Parameters
    ----------
    lmax : int
    kind : {"mse", "l1", "huber", "cosine", "geodesic"}
    weights : str or sequence of float
        A preset of :data:`WEIGHT_PRESETS` (default ``uniform``: ``w_l = 1``, the readout's) or lmax+1
        per-coefficient weights (:func:`degree_weights`).
    delta : float
        Huber threshold.
    symmetric : {"sample", "set"}
        Target among equivalent rotations: one drawn per sample and step (the paper), or the
        minimum over the set.
    reduction : {"batch_mean", "mean", "sum"}
        :data:`REDUCTIONS`: the scalar ``loss`` is the batch mean of eq. 1 (``per_sample``), that
        divided by M, or the batch's sum. ``per_sample`` is eq. 1 per sample in every case.
    weights_from : str or sequence of float, optional
        A schedule's first weights (:func:`scheduled_weights`): eq. 1 moves from them to
        ``weights`` over the first ``weights_ramp`` of training, as :meth:`set_progress` is told.
        None (the default): ``weights`` throughout.
    weights_ramp : float
        The fraction of training, in [0, 1], the schedule takes.
    """

    def __init__(self, lmax: int, kind: str = "mse", weights="uniform", delta: float = 1.0, symmetric: str = "sample",
                 reduction: str = "batch_mean", weights_from=None, weights_ramp: float = 0.5):
        super().__init__(symmetric)
        if kind not in WIGNER_KINDS:
            raise ValueError(f"loss.name must be one of {LOSSES}, got {kind!r}.")
        if not 0.0 <= float(weights_ramp) <= 1.0:
            raise ValueError(f"loss.weights_ramp must be a fraction of training in [0, 1], got {weights_ramp!r}.")
        self.reduction = _check_reduction(reduction)
        # ``weights``: the final weights, under the buffer name every earlier checkpoint has
        self.register_buffer("weights", torch.tensor(degree_weights(lmax, weights), dtype=torch.float64))
        start = None if weights_from is None else torch.tensor(degree_weights(lmax, weights_from), dtype=torch.float64)
        if start is not None and not (bool((start > 0).all()) and bool((self.weights > 0).all())):
            raise ValueError("loss.weights_from schedules between positive weights: every w_l of loss.weights_from and "
                             "loss.weights must be > 0.")
        self.register_buffer("start_weights", start, persistent=False)  # from the config, as ``weights`` is
        self.weights_ramp = float(weights_ramp)
        self.progress = 1.0 if start is None else 0.0
        self.lmax, self.kind, self.delta = lmax, kind, delta
        self.sizes = [(2 * l + 1) ** 2 for l in range(lmax + 1)]

    @property
    def scheduled(self) -> bool:
        """True when the weights follow a schedule (``weights_from`` given)."""
        return self.start_weights is not None

    def set_progress(self, progress: float) -> None:
        """Tell a scheduled loss how far training is (global step / total steps, in [0, 1])."""
        self.progress = float(progress)

    @property
    def current_weights(self) -> torch.Tensor:
        """The per-coefficient weights w_l (L+1,) eq. 1 uses now: ``weights``, or the schedule's at
        :attr:`progress` (:func:`scheduled_weights`)."""
        if self.start_weights is None:
            return self.weights
        return scheduled_weights(self.start_weights, self.weights, self.progress, self.weights_ramp)

    def per_degree(self, pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        """Unweighted errors per degree, shape (..., L+1), between flat vectors (..., M): the sum
        of the coefficient errors over each block (mse, l1, huber), or the block's error times its
        size (2l+1)² (cosine, geodesic), so that ``per_degree · w`` summed over l is the loss."""
        out = []
        for size, p, t in zip(self.sizes, torch.split(pred, self.sizes, -1), torch.split(target, self.sizes, -1)):
            if self.kind == "mse":
                out.append((p - t).pow(2).sum(-1))
            elif self.kind == "l1":
                out.append((p - t).abs().sum(-1))
            elif self.kind == "huber":
                out.append(nn.functional.huber_loss(p, t, reduction="none", delta=self.delta).sum(-1))
            else:
                pu = p / p.norm(dim=-1, keepdim=True).clamp_min(1e-12)
                tu = t / t.norm(dim=-1, keepdim=True).clamp_min(1e-12)
                if self.kind == "cosine":
                    out.append(size * (1 - (pu * tu).sum(-1)))
                else:  # angle between the blocks, 2·atan2(|â − b̂|, |â + b̂|): accurate at 0 and π
                    out.append(size * 2 * torch.atan2((pu - tu).norm(dim=-1), (pu + tu).norm(dim=-1)))
        return torch.stack(out, -1)

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor, n_equiv: torch.Tensor | None = None) -> LossOutput:
        _check_batch(pred, rotations, so3.wigner_dim(self.lmax), "pred")
        with _full_precision(pred.device):
            rots, valid = self.targets(rotations, n_equiv)
            target = so3.flat_wigner(rots, self.lmax)  # (B, K, M)
            pred = _float32_or_64(pred)
            e = self.per_degree(pred[:, None], target.to(pred.dtype))  # (B, K, L+1)
            per_set = (e * self.current_weights.to(e.dtype)).sum(-1)  # (B, K)
            if valid is not None:
                per_set = per_set.masked_fill(~valid, torch.inf)
            per_sample, best = per_set.min(dim=1)
        e_best = e.gather(1, best[:, None, None].expand(-1, 1, e.shape[-1]))[:, 0]
        # logged per degree as the block's mean error (comparable across degrees), unweighted
        terms = {f"{self.kind}_l{l}": (e_best[:, l] / self.sizes[l]).mean().detach() for l in range(self.lmax + 1)}
        return LossOutput(self.reduce(per_sample), per_sample, terms)

    def reduce(self, per_sample: torch.Tensor) -> torch.Tensor:
        """The scalar of eq. 1's per-sample values (B,) under :attr:`reduction`."""
        if self.reduction == "sum":
            return per_sample.sum()
        if self.reduction == "mean":
            return per_sample.mean() / sum(self.sizes)
        return per_sample.mean()


class DistributionLoss(_SymmetricTargets):
    """Cross-entropy over an SO(3) HEALPix grid against the grid point(s) nearest the truth.

    Parameters
    ----------
    lmax : int
    level : int
        Training grid level (default 3: 36 864 rotations).
    subset : int, optional
        Score a random subset of this many grid points (plus the targets) per step.
    symmetric : {"sample", "set"}
        Target among equivalent rotations: the grid point nearest one member drawn per sample
        and step (image2sphere), or ``−log Σ p`` over the points nearest every member.
    """

    def __init__(self, lmax: int, level: int = 3, subset: int | None = None, symmetric: str = "sample"):
        super().__init__(symmetric)
        a, b, g = so3.so3_healpix_angles(level, dtype=torch.float64)
        self.register_buffer("grid_wigner", so3.flat_wigner_from_angles(a, b, g, lmax).float().contiguous(), persistent=False)
        self.lmax, self.level, self.subset = lmax, level, subset

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor, n_equiv: torch.Tensor | None = None) -> LossOutput:
        _check_batch(pred, rotations, so3.wigner_dim(self.lmax), "pred")
        with _full_precision(pred.device):
            return self._forward(_float32_or_64(pred), rotations, n_equiv)

    def _forward(self, pred, rotations, n_equiv) -> LossOutput:
        rots, valid = self.targets(rotations, n_equiv)
        if valid is not None:  # padding repeats a real member: point it at that member's grid point
            rots = torch.where(valid[..., None, None], rots, rots[:, :1])
        target = so3.so3_healpix_nearest(rots, self.level).to(pred.device)  # (B, K)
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


class JointLoss(_SymmetricTargets):
    """``WignerLoss + weight · DistributionLoss``, both on the same target: under
    ``symmetric="sample"`` one equivalent rotation is drawn per sample and step and both terms see
    it (the paper's joint loss has one label per image)."""

    def __init__(self, wigner: WignerLoss, dist: DistributionLoss, weight: float = 1.0, symmetric: str = "sample"):
        super().__init__(symmetric)
        self.wigner, self.dist, self.weight = wigner, dist, weight

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor, n_equiv: torch.Tensor | None = None) -> LossOutput:
        if self.symmetric == "sample":
            rotations, n_equiv = sample_equivalent(rotations.detach(), n_equiv), None
        w, d = self.wigner(pred, rotations, n_equiv), self.dist(pred, rotations, n_equiv)
        per_sample = w.per_sample + self.weight * d.per_sample
        # the Wigner term reduced as configured (loss.reduction), the distribution term a batch mean
        return LossOutput(w.loss + self.weight * d.loss, per_sample, {**w.terms, **d.terms, "wigner": w.loss.detach()})


class ParametrizationLoss(_SymmetricTargets):
    """Loss of a non-Wigner head: ``mse`` on its target or ``geodesic`` on its decoding; with a
    set of equivalent rotations one member drawn per sample and step (``symmetric="sample"``) or
    the minimum over the set (``"set"``)."""

    def __init__(self, head: PoseHead, kind: str = "mse", symmetric: str = "sample"):
        super().__init__(symmetric)
        if head.name == "wigner":
            raise ValueError("ParametrizationLoss is for the non-Wigner heads; use WignerLoss for head='wigner'.")
        if kind not in ("mse", "geodesic"):
            raise ValueError(f"`kind` must be 'mse' or 'geodesic' for head {head.name!r}, got {kind!r}.")
        self.head, self.kind = head, kind

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor, n_equiv: torch.Tensor | None = None) -> LossOutput:
        _check_batch(pred, rotations, self.head.out_dim, "pred")
        with _full_precision(pred.device):
            pred = _float32_or_64(pred)
            rots, valid = self.targets(rotations, n_equiv)
            if self.kind == "mse":
                per_set = (pred[:, None] - self.head.target(rots).to(pred.dtype)).pow(2).mean(-1)
            else:
                per_set = so3.geodesic_distance(self.head.to_rotation(pred)[:, None], rots.to(pred.dtype), check=False)
            if valid is not None:
                per_set = per_set.masked_fill(~valid, torch.inf)
            per_sample = per_set.min(dim=1).values
        return LossOutput(per_sample.mean(), per_sample, {self.kind: per_sample.mean().detach()})


class DensityNLLLoss(_SymmetricTargets):
    """``−log p(R)`` of a density head (IPDF, matrix Fisher, rotation Laplace); see the module
    docstring.

    Parameters
    ----------
    head : nn.Module
        An :class:`~equipose.nn.density_heads.IPDFHead` or
        :class:`~equipose.nn.density_heads.MatrixDensityHead`.
    samples : int
        IPDF: random rotations per image and step beside the ground truth.
    symmetric : {"sample", "set"}
        Target among equivalent rotations: one member drawn per sample and step (the peers'
        papers), or the mean NLL over the set's real members (padding masked).
    """

    def __init__(self, head: nn.Module, samples: int = 4096, symmetric: str = "sample"):
        super().__init__(symmetric)
        if getattr(head, "name", None) not in DENSITY_HEADS:
            raise ValueError(f"loss=nll is the loss of the density heads {DENSITY_HEADS}; head "
                             f"{getattr(head, 'name', head)!r} needs its own loss.")
        if samples < 1:
            raise ValueError(f"`samples` must be ≥ 1, got {samples}.")
        self.head, self.samples = head, int(samples)

    def forward(self, pred: torch.Tensor, rotations: torch.Tensor, n_equiv: torch.Tensor | None = None) -> LossOutput:
        _check_batch(pred, rotations, self.head.out_dim, "pred")
        with _full_precision(pred.device):
            return self._forward(_float32_or_64(pred), rotations, n_equiv)

    def _forward(self, pred, rotations, n_equiv) -> LossOutput:
        if not torch.isfinite(pred).all():
            raise ValueError(f"the {self.head.name!r} head's output is non-finite: training diverged (lower "
                             f"optimizer.lr or set trainer.gradient_clip_val).")
        rots, valid = self.targets(rotations, n_equiv)
        rots = rots.to(pred.dtype)  # (B, K, 3, 3)
        if self.head.name == "ipdf":
            b, k = rots.shape[:2]
            noise = so3.random_rotations(b * self.samples, dtype=pred.dtype, device=pred.device).reshape(b, self.samples, 3, 3)
            scores = self.head.score(pred, torch.cat([rots, noise], dim=1))  # (B, K + S)
            truth, others = scores[:, :k], scores[:, k:]
            log_z = torch.logsumexp(torch.cat([truth[:, :, None], others[:, None].expand(-1, k, -1)], 2), dim=2)  # (B, K)
            log_p = truth - log_z + math.log((self.samples + 1) / math.pi**2)
        else:
            log_p = self.head.log_density(pred, rots)  # (B, K)
        if valid is None:
            per_sample = -log_p.mean(dim=1)
        else:
            per_sample = -(log_p * valid).sum(dim=1) / valid.sum(dim=1)
        return LossOutput(per_sample.mean(), per_sample, {"nll": per_sample.mean().detach()})


def build_loss(name: str, head: nn.Module, *, weights="uniform", delta: float = 1.0, level: int = 3,
               subset: int | None = None, dist_weight: float = 1.0, samples: int = 4096,
               symmetric: str = "sample", reduction: str = "batch_mean", weights_from=None,
               weights_ramp: float = 0.5) -> nn.Module:
    """A loss by name for a head (configs): Wigner kinds, ``dist``, ``joint``; for the other
    heads ``mse`` or ``geodesic`` (:class:`ParametrizationLoss`); ``nll`` for the density heads
    (:class:`DensityNLLLoss`). ``symmetric`` (``sample`` | ``set``) is every loss's target among
    equivalent rotations; ``weights`` the Wigner losses' w_l (:func:`degree_weights`),
    ``weights_from`` and ``weights_ramp`` their schedule (:func:`scheduled_weights`) and
    ``reduction`` their scalar (:data:`REDUCTIONS`)."""
    _check_symmetric(symmetric)
    _check_reduction(reduction)
    if head.name in DENSITY_HEADS:
        if name != "nll":
            raise ValueError(f"the {head.name!r} head is trained by its negative log-likelihood: use loss=nll "
                             f"(or method={head.name}), not loss={name!r}.")
        return DensityNLLLoss(head, samples, symmetric)
    if name == "nll":
        raise ValueError(f"loss=nll is for the density heads {DENSITY_HEADS}; head {head.name!r} has no density "
                         f"(the Wigner head's distribution loss is loss=dist).")
    if head.name != "wigner":
        return ParametrizationLoss(head, name, symmetric)
    if name in WIGNER_KINDS:
        return WignerLoss(head.lmax, name, weights, delta, symmetric, reduction, weights_from, weights_ramp)
    if name == "dist":
        return DistributionLoss(head.lmax, level, subset, symmetric)
    if name == "joint":
        return JointLoss(WignerLoss(head.lmax, "mse", weights, delta, symmetric, reduction, weights_from, weights_ramp),
                         DistributionLoss(head.lmax, level, subset, symmetric), dist_weight, symmetric)
    raise ValueError(f"`loss` must be one of {LOSSES}, got {name!r}.")
