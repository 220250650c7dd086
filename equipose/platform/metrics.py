"""torchmetrics ``Metric``s of the platform, correct under DDP.

- :class:`RotationErrorMetric` — geodesic errors (with equivalent sets), summarised per class,
  as the mean over classes and globally (:func:`~equipose.platform.functional.summarize_errors`).
  Medians need every error, so the states are concatenated across processes (``cat``).
- :class:`LogLikelihoodMetric` — mean IPDF log-likelihood per class and over classes; states are
  per-class sums and counts (``sum``).
- :class:`DegreeFitMetric` — the per-degree diagnostic of a Wigner-D prediction
  (:func:`~equipose.platform.functional.degree_fit`) per class, as the mean over classes and
  globally; states are per-class sums and counts (``sum``).
"""

from __future__ import annotations

import torch
from torchmetrics import Metric
from torchmetrics.utilities import dim_zero_cat

from .functional import DEGREE_MEASURES, THRESHOLDS, degree_fit, rotation_error_deg, summarize_errors

__all__ = ["RotationErrorMetric", "LogLikelihoodMetric", "DegreeFitMetric"]


def _cat(state, dtype) -> torch.Tensor:
    """A ``cat`` state as one tensor: a list of batches locally, already one tensor after a
    distributed sync."""
    if torch.is_tensor(state):
        return state
    return dim_zero_cat(state) if state else torch.zeros(0, dtype=dtype)


class RotationErrorMetric(Metric):
    """Acc@k, median and mean geodesic error: per class, class mean and global.

    Parameters
    ----------
    class_names : sequence of str
    thresholds : sequence of float
        Degrees; ``Acc@k`` counts errors ≤ k.
    """

    full_state_update = False
    higher_is_better = False

    def __init__(self, class_names, thresholds=THRESHOLDS, **kwargs):
        super().__init__(**kwargs)
        self.class_names, self.thresholds = tuple(class_names), tuple(thresholds)
        self.add_state("errors", default=[], dist_reduce_fx="cat")
        self.add_state("classes", default=[], dist_reduce_fx="cat")

    def update(self, pred: torch.Tensor, target: torch.Tensor, cls: torch.Tensor, n_equiv: torch.Tensor | None = None) -> None:
        """pred (B, 3, 3); target (B, 3, 3) or (B, K, 3, 3); cls (B,); n_equiv (B,) optional."""
        self.errors.append(rotation_error_deg(pred.float(), target.float(), n_equiv).detach())
        self.classes.append(cls.detach().long())

    def compute(self) -> dict:
        errors, classes = _cat(self.errors, torch.float32), _cat(self.classes, torch.long)
        return summarize_errors(errors.cpu(), classes.cpu(), self.class_names, self.thresholds)


class LogLikelihoodMetric(Metric):
    """Mean log-likelihood (IPDF) per class and over classes."""

    full_state_update = False
    higher_is_better = True

    def __init__(self, class_names, **kwargs):
        super().__init__(**kwargs)
        self.class_names = tuple(class_names)
        n = len(self.class_names)
        self.add_state("total", default=torch.zeros(n, dtype=torch.float64), dist_reduce_fx="sum")
        self.add_state("count", default=torch.zeros(n, dtype=torch.float64), dist_reduce_fx="sum")

    def update(self, loglik: torch.Tensor, cls: torch.Tensor) -> None:
        """loglik (B,) natural-log densities; cls (B,)."""
        self.total.index_add_(0, cls.long(), loglik.detach().double())
        self.count.index_add_(0, cls.long(), torch.ones_like(loglik, dtype=torch.float64))

    def compute(self) -> dict:
        seen = self.count > 0
        out = {f"per_class/{n}/loglik": float(self.total[c] / self.count[c]) for c, n in enumerate(self.class_names) if seen[c]}
        if bool(seen.any()):
            out["loglik"] = float((self.total[seen] / self.count[seen]).mean())
            out["global/loglik"] = float(self.total.sum() / self.count.sum())
        return out


class DegreeFitMetric(Metric):
    """Per-degree fit of predicted Wigner-D coefficients (:func:`~equipose.platform.functional.degree_fit`).

    ``compute`` returns, for each measure m of :data:`~equipose.platform.functional.DEGREE_MEASURES`
    (``fit``, ``cosine``, ``residual``) and degree l: ``per_class/<name>/degree_<m>_l<l>`` (the
    class's mean over its images), ``degree_<m>_l<l>`` (the mean over classes, as every figure
    of the tables) and ``global/degree_<m>_l<l>`` (the mean over images).

    Parameters
    ----------
    class_names : sequence of str
    lmax : int
    """

    full_state_update = False

    def __init__(self, class_names, lmax: int, **kwargs):
        super().__init__(**kwargs)
        self.class_names, self.lmax = tuple(class_names), int(lmax)
        n = len(self.class_names)
        self.add_state("total", default=torch.zeros(n, len(DEGREE_MEASURES), lmax + 1, dtype=torch.float64), dist_reduce_fx="sum")
        self.add_state("count", default=torch.zeros(n, dtype=torch.float64), dist_reduce_fx="sum")

    def update(self, pred: torch.Tensor, rotations: torch.Tensor, cls: torch.Tensor) -> None:
        """pred (B, M) flat Wigner vectors; rotations (B, 3, 3) in the prediction's frame; cls (B,)."""
        values = degree_fit(pred.detach(), rotations.detach(), self.lmax)
        self.total.index_add_(0, cls.long(), values)
        self.count.index_add_(0, cls.long(), torch.ones(values.shape[0], dtype=torch.float64, device=values.device))

    def compute(self) -> dict:
        seen = self.count > 0
        if not bool(seen.any()):
            return {}
        per = self.total[seen] / self.count[seen][:, None, None]  # (C seen, measures, L+1)
        pooled = self.total.sum(0) / self.count.sum()
        names = [n for c, n in enumerate(self.class_names) if seen[c]]
        out = {}
        for i, m in enumerate(DEGREE_MEASURES):
            for l in range(self.lmax + 1):
                key = f"degree_{m}_l{l}"
                out.update({f"per_class/{n}/{key}": float(per[j, i, l]) for j, n in enumerate(names)})
                out[key] = float(per[:, i, l].mean())
                out[f"global/{key}"] = float(pooled[i, l])
        return out
