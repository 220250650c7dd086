"""The tests the verdict rule is made of (:mod:`equipose.report.claims`), as plain functions over
per-seed values: Welch's interval and test for two independent samples, the paired t for rows read
from the same runs, Schuirmann's two one-sided tests (TOST) for an equivalence against a margin,
an exact permutation test beside either, and Holm's step-down over a family of p-values.

Every function takes the *gap* in the claim's direction: ``d = a − b`` for a metric that is better
high, ``b − a`` for one better low (``*_deg``), so that a positive gap is the claim's side. Two-sided
p-values throughout; ``scipy.stats`` (``ttest_ind(equal_var=False)``, ``ttest_rel``,
``permutation_test``) is what the tests of this module compare against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

__all__ = ["Test", "welch", "welch_from_moments", "paired", "tost", "exact_permutation_p", "exact_floor", "holm"]


@dataclass(frozen=True)
class Test:
    """One comparison of two rows.

    Attributes
    ----------
    gap : float
        The mean difference (claim's direction positive; paired: the mean of the per-seed
        differences).
    low, high : float
        Its two-sided ``confidence`` interval.
    p : float
        Two-sided p-value of "gap = 0".
    dof : float
        Degrees of freedom of the t reference (Welch–Satterthwaite, or n − 1 paired).
    se : float
        Standard error of the gap.
    name : str
        ``"welch"`` or ``"paired t"``.
    """

    gap: float
    low: float
    high: float
    p: float
    dof: float
    se: float
    name: str

    def one_sided(self, bound: float, above: bool) -> float:
        """p of H1 "gap > bound" (``above``) or "gap < bound" on this test's t reference."""
        from scipy.stats import t

        if self.se == 0:
            return 0.0 if (self.gap > bound if above else self.gap < bound) else 1.0
        z = (self.gap - bound) / self.se
        return float(t.sf(z, self.dof) if above else t.cdf(z, self.dof))


def _t_test(gap: float, se: float, dof: float, name: str, confidence: float) -> Test:
    from scipy.stats import t

    if se == 0:
        p = 1.0 if gap == 0 else 0.0
        return Test(gap, gap, gap, p, dof, 0.0, name)
    q = float(t.ppf(0.5 + confidence / 2, dof))
    p = float(2 * t.sf(abs(gap) / se, dof))
    return Test(gap, gap - q * se, gap + q * se, p, dof, se, name)


def welch_from_moments(gap: float, a: tuple, b: tuple, confidence: float = 0.95) -> Test:
    """Welch's test from each row's ``(variance of its value, degrees of freedom)``: a row of n
    seeds is ``(s² / n, n − 1)``; a one-seed reading whose spread a yardstick row of ``n_y``
    seeds stands in for is ``(s_y², n_y − 1)``."""
    (va, da), (vb, db) = a, b
    total = va + vb
    if total <= 0:
        return _t_test(gap, 0.0, math.inf, "welch", confidence)
    dof = total**2 / sum(v * v / d for v, d in ((va, da), (vb, db)) if v > 0)
    return _t_test(gap, math.sqrt(total), dof, "welch", confidence)


def welch(a, b, lower_is_better: bool = False, confidence: float = 0.95) -> Test:
    """Welch's two-sample test of the rows' per-seed values ``a`` and ``b`` (at least two each)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    sign = -1.0 if lower_is_better else 1.0
    gap = sign * (a.mean() - b.mean())
    return welch_from_moments(gap, (a.var(ddof=1) / len(a), len(a) - 1), (b.var(ddof=1) / len(b), len(b) - 1), confidence)


def paired(a, b, lower_is_better: bool = False, confidence: float = 0.95) -> Test:
    """The paired t over per-seed differences (``a[i]`` and ``b[i]`` read from the same run)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = (-1.0 if lower_is_better else 1.0) * (a - b)
    n = len(d)
    se = float(d.std(ddof=1) / math.sqrt(n))
    return _t_test(float(d.mean()), se, n - 1, "paired t", confidence)


def tost(test: Test, margin: float) -> float:
    """Schuirmann's two one-sided tests: the p of "|gap| < margin" (the larger of the p-values of
    "gap > −margin" and "gap < margin"). Small: the rows are equivalent within the margin."""
    return max(test.one_sided(-margin, above=True), test.one_sided(margin, above=False))


def exact_permutation_p(a, b, is_paired: bool) -> float:
    """Two-sided exact permutation p of the mean difference: every split of the pooled values
    (independent) or every sign pattern of the differences (paired), as ``scipy.stats.
    permutation_test`` with ``n_resamples=inf`` computes it."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if is_paired:
        d = a - b
        stats = [abs((d * np.array(signs)).mean()) for signs in _signs(len(d))]
        observed = abs(d.mean())
    else:
        pooled, n = np.concatenate([a, b]), len(a)
        stats = []
        for idx in combinations(range(len(pooled)), n):
            mask = np.zeros(len(pooled), bool)
            mask[list(idx)] = True
            stats.append(abs(pooled[mask].mean() - pooled[~mask].mean()))
        observed = abs(a.mean() - b.mean())
    stats = np.asarray(stats)
    return float(np.mean(stats >= observed - 1e-12 * max(1.0, observed)))


def _signs(n: int):
    for k in range(2**n):
        yield [1.0 if (k >> i) & 1 else -1.0 for i in range(n)]


def exact_floor(na: int, nb: int, is_paired: bool) -> float:
    """The smallest two-sided p the exact permutation test can give: ``2 / C(na + nb, na)``
    (independent; 0.1 at 3 against 3 seeds) or ``2 / 2^n`` (paired; 0.0625 at 5 seeds)."""
    return 2.0 / 2**na if is_paired else 2.0 / math.comb(na + nb, na)


def holm(pvalues) -> list[float]:
    """Holm's step-down adjusted p-values, in the order given (NaN entries left out of the family
    and returned NaN): ``p̃_(i) = max_{j ≤ i} min(1, (m − j + 1) p_(j))``."""
    p = [float(v) for v in pvalues]
    order = sorted((v, i) for i, v in enumerate(p) if not math.isnan(v))
    m, out, running = len(order), [math.nan] * len(p), 0.0
    for rank, (v, i) in enumerate(order):
        running = max(running, min(1.0, (m - rank) * v))
        out[i] = running
    return out
