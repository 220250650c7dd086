"""Figures of a report: a bar chart with error bars per table and the few-shot curve.

Our bars are the mean over seeds with the sample standard deviation as error bar (one dot per
seed on top); the paper's value of the same row, where the paper has one, is a hollow diamond.
A paper row belongs to one of ours when its label is our row's label or starts with it and a
space ("ours (ResNet-50)" → ``ours``), or is the paper label a table's ``aliases`` give ours
(``spherical_dense`` → ``spherical``: the recipe's variant of the paper's row).
The at-a-glance figure of ``results/README.md`` (:func:`glance_chart`) shows each claim's gap in
units of its noise (:mod:`equipose.report.claims`).
"""

from __future__ import annotations

import textwrap

import matplotlib.ticker
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

__all__ = ["bar_chart", "fewshot_curve", "glance_chart", "matching_reference"]


def matching_reference(label: str, references: dict, aliases: dict | None = None) -> dict | None:
    """The paper row of one of our rows (see the module docstring), or None."""
    label = (aliases or {}).get(label, label)
    for ref_label, values in references.items():
        if ref_label == label or ref_label.startswith(label + " "):
            return values
    return None


def bar_chart(labels: list[str], rows: list[dict], metrics: list[tuple[str, str]], references: dict, title: str, path: str,
              aliases: dict | None = None):
    """One panel per metric ``(header, metrics.json key)``: bars of mean ± std over seeds.

    Parameters
    ----------
    labels : list of str
        Row labels (x axis).
    rows : list of dict
        :class:`~equipose.report.rows.Row` s, in the order of ``labels``.
    references : dict
        ``{label: {key: value}}`` paper rows (:func:`~equipose.report.paper_tables.reference_rows`).
    aliases : dict, optional
        ``{our label: paper label}`` where a row of ours is the paper's under another name.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=(max(5.0, 1.1 * len(labels)) * len(metrics) / 1.4, 4.2))  # no pyplot state: nothing to close
    axes = fig.subplots(1, len(metrics), squeeze=False)
    x = list(range(len(labels)))
    for ax, (header, key) in zip(axes[0], metrics):
        means = [r.mean_std(key)[0] for r in rows]
        stds = [r.mean_std(key)[1] for r in rows]
        ax.bar(x, means, yerr=stds, capsize=4, color="#4c72b0", alpha=0.85, label="ours (mean ± std)")
        for i, r in enumerate(rows):
            seeds = r.values.get(key, [])
            ax.plot([i] * len(seeds), seeds, "k.", markersize=4)
        paper = [(i, (matching_reference(lab, references, aliases) or {}).get(key)) for i, lab in enumerate(labels)]
        paper = [(i, v) for i, v in paper if v is not None]
        if paper:
            ax.plot([i for i, _ in paper], [v for _, v in paper], "D", mfc="none", mec="#c44e52", markersize=8, label="paper")
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=30, ha="right")
        ax.set_title(header)
        ax.grid(axis="y", alpha=0.3)
    axes[0][0].legend(fontsize=8)
    _suptitle(fig, title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return fig


def fewshot_curve(series: dict, metrics: list[tuple[str, str]], title: str, path: str):
    """Accuracy and median against views per CAD model, one line per method.

    Parameters
    ----------
    series : dict
        ``{method label: [(views, row), ...]}`` with :class:`~equipose.report.rows.Row` s.
    """
    fig = Figure(figsize=(5.0 * len(metrics), 4.0))
    axes = fig.subplots(1, len(metrics), squeeze=False)
    for ax, (header, key) in zip(axes[0], metrics):
        for name, points in series.items():
            points = sorted(points, key=lambda p: p[0])
            xs = [p[0] for p in points]
            means = [p[1].mean_std(key)[0] for p in points]
            stds = [p[1].mean_std(key)[1] for p in points]
            ax.errorbar(xs, means, yerr=stds, marker="o", capsize=3, label=name)
        ax.set_xscale("log")
        views = sorted({p[0] for points in series.values() for p in points})
        ax.set_xticks(views, [f"{v:g}" for v in views])  # the swept views, not log-scale decades
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("training views per CAD model")
        ax.set_title(header)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    _suptitle(fig, title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return fig


def _suptitle(fig, title: str) -> None:
    """The figure's title, wrapped to its width (a long caption over one panel is not cut off)."""
    fig.suptitle(textwrap.fill(title, width=max(36, int(11 * fig.get_figwidth()))), fontsize=10)



_COLOURS = {"holds": "#55a868", "does not hold": "#c44e52", "inconclusive": "#8c8c8c"}
_CLIP = 6.0  # −log10 p beyond 6 is drawn at the edge (a triangle)


# each regime's marker and whether it is filled (the keys: equipose.report.regimes.REGIMES' names)
_MARKERS = {"today": ("D", True), "former": ("s", False), "early": ("o", True)}


def glance_chart(decided: list, path: str):
    """Each claim's evidence as the verdict rule reads it: ``±(−log10 p̃)``, ``p̃`` its
    Holm-adjusted p, positive in the direction of its gap (an equality: positive toward "≈"),
    one row per claim, one marker per regime; the claim is decided beyond the dashed lines
    (``−log10 α``: 0.05, or 0.025 a look for a table given seeds after looking, dotted).
    Claims without a verdict (insufficient, or a regime not yet run) have no marker.

    Parameters
    ----------
    decided : list of (str, list)
        ``[(regime, [Decided, ...]), ...]`` (:func:`equipose.report.readme.glance_table`), the
        lists in the same claim order; the regimes named as in :data:`equipose.report.regimes.REGIMES`.
    """
    import math

    from .regimes import regime as regime_of

    names = [f"{d.table}: {d.claim.name(d.header)}" for d in decided[0][1]]
    fig = Figure(figsize=(9.0, 0.26 * len(names) + 1.2))
    ax = fig.subplots()
    for k, (regime, claims) in enumerate(decided):
        marker, filled = _MARKERS[regime]
        offset = (k - (len(decided) - 1) / 2) * 0.22  # each regime a little above or below the claim's line
        for i, d in enumerate(claims):
            o = d.outcome
            if o is None or o.verdict == "insufficient" or math.isnan(o.p_adjusted):
                continue
            z = (1 if o.direction == "holds" else -1) * -math.log10(max(o.p_adjusted, 1e-300))
            clipped = max(-_CLIP, min(_CLIP, z))
            m = marker if clipped == z else (">" if z > 0 else "<")
            ax.plot([clipped], [i + offset], m, color=_COLOURS[o.verdict], markersize=6,
                    mfc=_COLOURS[o.verdict] if filled else "none")
    for alpha, style in ((0.05, "--"), (0.025, ":")):
        for sign in (-1, 1):
            ax.axvline(sign * -math.log10(alpha), color="k", lw=0.6, ls=style)
    ax.axvline(0, color="k", lw=0.6)
    ax.set_yticks(range(len(names)), names, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(-_CLIP - 0.5, _CLIP + 0.5)
    ax.set_xlabel("±(−log10 of the Holm-adjusted p): positive toward the claim, negative against it (beyond ±6 at the edge)",
                  fontsize=8)
    handles = [*(Line2D([], [], marker=_MARKERS[regime][0], ls="", color="k", mfc="k" if _MARKERS[regime][1] else "none",
                        label=regime_of(regime).label) for regime, _ in decided),
               *(Line2D([], [], marker="o", ls="", color=c, label=v) for v, c in _COLOURS.items())]
    ax.legend(handles=handles, fontsize=7, loc="lower right")
    ax.grid(axis="x", alpha=0.3)
    ax.set_title("Each claim's evidence under the verdict rule (Holm within its table, α = 0.05 a table)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")  # the longest claim names stay whole
    return fig
