"""The regimes the published tables were measured in: one table that the report, ``reproduce``,
the README renderer and the tests all read.

A regime is a recipe the tables ran under; each has one folder under ``results/``. Today's
defaults are at the root (``results/methods.md`` is Table 1); each earlier regime keeps its tables,
rebuildable from their records, in a folder of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Regime", "REGIMES", "TODAY", "regime", "RESULTS"]

RESULTS = "results"  # the results folder, relative to the repository root


@dataclass(frozen=True)
class Regime:
    """One regime of published tables.

    Attributes
    ----------
    name : str
        Its key (``today``, ``former``, ``early``, ``gpu``).
    folder : str
        Under ``results/`` (``""``: the root).
    experiment : str
        The command-line settings its tables ran with (beside each table's own sweep).
    label : str
        How a page names it.
    """

    name: str
    folder: str
    experiment: str
    label: str

    @property
    def path(self) -> str:
        """The folder relative to the repository root (``results``, ``results/former``...)."""
        return f"{RESULTS}/{self.folder}" if self.folder else RESULTS


REGIMES = (
    Regime("today", "", "experiment=cpu_tier", "the CPU tier, today's defaults"),
    Regime("former", "former", "experiment=cpu_tier model.s2_filter=spatial loss.weights=paper",
           "the CPU tier, former defaults (spatial S² filter, unit-block weights)"),
    Regime("early", "early", "experiment=cpu_early", "early training (3 epochs of cpu_early)"),
    Regime("gpu", "gpu", "experiment=modelnet10_ablation trainer=gpu", "the paper's recipe on a GPU"),
)
TODAY = REGIMES[0]


def regime(name: str) -> Regime:
    """The regime called ``name``.

    Raises
    ------
    ValueError
        An unknown name (the message lists the known ones).
    """
    for r in REGIMES:
        if r.name == name:
            return r
    raise ValueError(f"unknown regime {name!r}; choose one of {[r.name for r in REGIMES]}.")
