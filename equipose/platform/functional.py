"""Functional helpers behind the metrics: errors against (sets of) ground truths and summaries.

Conventions: errors are geodesic angles in **degrees**; ``Acc@k`` is the fraction of errors
``θ ≤ k`` (IPDF's comparison); ``flip150`` the fraction ``θ ≥ 150°`` (near half-turn flips,
the error a median hides: it tells "more predictions near the truth and more flips" apart); class-level figures are the **mean over classes** of per-class
statistics (the paper's and every peer's convention), global ones pool all samples.
"""

from __future__ import annotations

import torch

from equipose import so3

__all__ = ["rotation_error_deg", "summarize_errors", "asymmetric_class_mean", "degree_fit", "DEGREE_MEASURES", "THRESHOLDS"]

THRESHOLDS = (3, 5, 10, 15, 30)
FLIP_DEG = 150.0


def rotation_error_deg(pred: torch.Tensor, target: torch.Tensor, n_equiv: torch.Tensor | None = None) -> torch.Tensor:
    """Geodesic error in degrees, (B,), of predictions (B, 3, 3) against ground truths (B, 3, 3)
    or sets of equivalent ground truths (B, K, 3, 3) — the minimum over the first ``n_equiv[b]``."""
    if target.dim() == 3:
        return torch.rad2deg(so3.geodesic_distance(pred, target))
    err = torch.rad2deg(so3.geodesic_distance(pred[:, None], target))  # (B, K)
    if n_equiv is not None:
        k = torch.arange(target.shape[1], device=target.device)
        err = err.masked_fill(k[None] >= n_equiv[:, None].to(target.device), float("inf"))
    return err.min(dim=1).values


DEGREE_MEASURES = ("fit", "cosine", "residual")
"""The per-degree measures of :func:`degree_fit`, in its output order."""


def degree_fit(pred: torch.Tensor, rotations: torch.Tensor, lmax: int) -> torch.Tensor:
    """How well each degree of a predicted flat Wigner vector matches the truth's.

    For each degree l, with Ψ_l(R) = √(2l+1)·D^l(R) flattened (squared norm (2l+1)², the
    image2sphere layout of :func:`equipose.so3.flat_wigner`) and Ψ̂_l the prediction's block:

    - ``fit`` — ⟨Ψ̂_l, Ψ_l(R)⟩ / ‖Ψ_l(R)‖²: the projection of the prediction on the truth's block;
      1 = the degree learned exactly, 0 = not at all (scale-dependent: the regression target of
      eq. 1 has scale 1, a distribution's logits any scale);
    - ``cosine`` — cos∠(Ψ̂_l, Ψ_l(R)): the same without the scale, comparable across losses;
    - ``residual`` — ‖Ψ̂_l − Ψ_l(R)‖ / ‖Ψ_l(R)‖: 0 = exact, 1 = as far as a zero prediction.

    Parameters
    ----------
    pred : torch.Tensor
        (B, M) predicted flat Wigner vectors, M = Σ_l (2l+1)², in the frame of ``rotations``.
    rotations : torch.Tensor
        (B, 3, 3) ground-truth rotations (the network frame of the prediction).
    lmax : int

    Returns
    -------
    torch.Tensor
        (B, 3, L+1) float64: ``fit``, ``cosine``, ``residual`` (:data:`DEGREE_MEASURES`) per degree.
    """
    pred = pred.double()
    target = so3.flat_wigner(rotations.double(), lmax)
    if pred.shape != target.shape:
        raise ValueError(f"`pred` must have shape {tuple(target.shape)} (B, M) for lmax = {lmax}, got {tuple(pred.shape)}.")
    sizes = [(2 * l + 1) ** 2 for l in range(lmax + 1)]
    out = []
    for size, p, t in zip(sizes, torch.split(pred, sizes, -1), torch.split(target, sizes, -1)):
        dot = (p * t).sum(-1)
        fit = dot / size  # ‖Ψ_l(R)‖² = (2l+1)²
        cosine = dot / (p.norm(dim=-1).clamp_min(1e-300) * size ** 0.5)
        residual = (p - t).norm(dim=-1) / size ** 0.5
        out.append(torch.stack([fit, cosine, residual], -1))
    return torch.stack(out, -1)


def _stats(err: torch.Tensor, thresholds) -> dict[str, float]:
    out = {"median_deg": float(err.median()), "mean_deg": float(err.mean())}
    out.update({f"acc{k}": float((err <= k).float().mean()) for k in thresholds})
    out["flip150"] = float((err >= FLIP_DEG).float().mean())
    return out


def summarize_errors(errors: torch.Tensor, classes: torch.Tensor, class_names, thresholds=THRESHOLDS) -> dict:
    """Per-class, class-mean and global statistics of errors (N,) with class ids (N,).

    Returns ``{"<stat>": class mean, "global/<stat>": pooled, "per_class/<name>/<stat>": ...,
    "count": N}`` for stat in median_deg, mean_deg, acc<k>, flip150; classes without samples are left out
    of the class mean.
    """
    out: dict[str, float] = {"count": int(errors.numel())}
    if errors.numel() == 0:
        return out
    per = {}
    for c, name in enumerate(class_names):
        mask = classes == c
        if bool(mask.any()):
            per[name] = _stats(errors[mask], thresholds)
            out.update({f"per_class/{name}/{k}": v for k, v in per[name].items()})
    for key in next(iter(per.values())):
        out[key] = sum(p[key] for p in per.values()) / len(per)
    out.update({f"global/{k}": v for k, v in _stats(errors, thresholds).items()})
    return out


def asymmetric_class_mean(values: dict, class_names, symmetric_classes) -> dict:
    """``asymmetric/<metric>``: the mean of ``per_class/<name>/<metric>`` over the classes seen
    that are not in ``symmetric_classes``; ``asymmetric/classes`` lists them."""
    keep = [n for n in class_names if n not in symmetric_classes and f"per_class/{n}/median_deg" in values]
    if not keep:
        return {}
    metrics = sorted({k.rsplit("/", 1)[1] for k in values if k.startswith(f"per_class/{keep[0]}/")} - {"count"})
    out = {f"asymmetric/{m}": sum(values[f"per_class/{n}/{m}"] for n in keep) / len(keep) for m in metrics}
    out["asymmetric/classes"] = ",".join(keep)
    return out
