"""The verdicts of a folder of published tables: each table's claims
(:func:`~equipose.report.paper_tables.table_claims`) decided from its ``<table>.csv`` by the rule
of :mod:`equipose.report.claims`.

A published CSV has, per metric, ``<header>_mean`` and ``<header>_std`` columns and the number of
seeds of each row (``jobs_done``); the paper's values come from
:data:`~equipose.report.paper_tables.PAPER_TABLES` (the transcription, not the copy in an older
CSV).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass

from .claims import Claim, Outcome, Stat, decide_family, evaluate, paper_gap, table_alpha
from .errors import ReportError
from .paper_tables import PAPER_TABLES, reference_rows, table_claims, table_columns

__all__ = ["PublishedTable", "Decided", "read_table", "decide", "decide_folder", "declared_rows", "sweep_rows", "declared_seeds",
           "is_paired"]


def _float(text: str) -> float:
    try:
        return float(text) if text not in ("", None) else math.nan
    except ValueError:
        return math.nan


@dataclass
class PublishedTable:
    """A published table as read back: ``ours[label][header] = Stat``, the CSV's path, its
    per-seed values ``seeds[label][header] = {seed: value}`` (from ``<table>.seeds.csv``; empty
    without one) and ``jobs[label]``, the jobs the row has in its sweeps (finished or not)."""

    name: str
    path: str
    ours: dict
    headers: list
    seeds: dict
    jobs: dict = None


def read_table(folder: str, table: str) -> PublishedTable | None:
    """``<folder>/<table>.csv`` (and ``.seeds.csv`` beside it) read back; None when absent."""
    path = os.path.join(folder, f"{table}.csv")
    if not os.path.isfile(path):
        return None
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except (OSError, csv.Error) as e:
        raise ReportError(f"{path} cannot be read as a CSV ({e}): re-publish the table with python -m equipose.report.") from None
    if not rows or "setting" not in rows[0]:
        raise ReportError(f"{path} has no 'setting' column or no rows: re-publish the table with python -m equipose.report.")
    headers = [c[: -len("_mean")] for c in rows[0] if c.endswith("_mean")]
    ours, jobs = {}, {}
    for r in rows:
        if r.get("source") != "ours":
            continue
        total = _float(r.get("jobs", ""))
        jobs[r["setting"]] = 0 if math.isnan(total) else int(total)
        n = int(_float(r.get("jobs_done", "")) if not math.isnan(_float(r.get("jobs_done", ""))) else 0)
        ours[r["setting"]] = {h: Stat(_float(r[f"{h}_mean"]), _float(r.get(f"{h}_std", "")), n) for h in headers}
    seeds: dict = {}
    seeds_path = os.path.join(folder, f"{table}.seeds.csv")
    if os.path.isfile(seeds_path):
        with open(seeds_path, newline="") as f:
            for r in csv.DictReader(f):
                for h, v in r.items():
                    if h not in ("setting", "seed", "job", "status") and v not in ("", None):
                        seeds.setdefault(r["setting"], {}).setdefault(h, {})[r["seed"]] = _float(v)
    return PublishedTable(table, path, ours, headers, seeds, jobs)


@dataclass
class Decided:
    """One claim decided: the claim, its column header, our outcome and the paper's gap (NaN
    where the claim is not a paper claim) against its row."""

    table: str
    claim: Claim
    header: str
    outcome: Outcome | None  # None: the table is not published in this folder
    paper_gap: float
    paper_against: str | None
    # what the comparison was computed from: the claim's column and both rows' per-seed values
    # (an ordering or an equality with a seeds CSV); two claims with the same are one comparison
    # on the same runs (a table's row shared from another's records), which counts once
    runs: tuple | None = None


def _header(table: str, claim: Claim) -> str:
    columns = table_columns(table)
    for header, key in columns.items():
        if key == claim.metric:
            return header
    raise ReportError(f"the claim '{claim.name()}' of the table {table} names the metric {claim.metric}, which the table "
                      f"{table} does not have (its columns: {', '.join(columns.values())}): fix the claim in "
                      f"equipose/report/paper_tables.py.")


def _yardstick(table: str, folder: str, header: str) -> Stat | None:
    spec = PAPER_TABLES[table].get("yardstick")
    if not spec:
        return None
    other = read_table(folder, spec[0])
    if other is None or spec[1] not in other.ours or header not in other.ours[spec[1]]:
        return None
    stat = other.ours[spec[1]][header]
    return stat if stat.n >= 2 else None


_CONF = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "conf")


def sweep_rows(table: str) -> list:
    """The values the table's sweep file (``conf/sweep/<sweep>.yaml``) lists for the table's key
    (``loss.weights: paper,wigner_d,...``), in its order; empty where it lists none plainly."""
    from omegaconf import OmegaConf

    spec = PAPER_TABLES[table]
    run, key = spec.get("run"), spec.get("key")
    path = os.path.join(_CONF, "sweep", f"{run.sweep}.yaml") if run is not None and run.sweep else None
    if key and path and os.path.isfile(path):
        params = OmegaConf.select(OmegaConf.load(path), "hydra.sweeper.params") or {}
        value = params.get(key)
        if isinstance(value, str) and "(" not in value:  # a plain list, not range(...) or choice(...)
            return [v.strip() for v in value.split(",")]
    return []


def declared_rows(table: str) -> set:
    """The rows a table is to have: its paper rows, and the values its sweep file lists for the
    table's key (:func:`sweep_rows`)."""
    return set(reference_rows(table)) | set(sweep_rows(table))


def _stats_under_claim_names(table: str, stats: dict) -> dict:
    """``stats`` with each row of ours also under the paper's name its table's ``aliases`` give
    it, where no row of ours has that name: a claim names the paper's row (``spherical``), which
    one regime runs as the recipe's variant (the early recipe's ``spherical_dense``) and another
    as itself (the tier's ``spherical``)."""
    aliases = PAPER_TABLES.get(table, {}).get("aliases", {})
    extra = {aliases[label]: stat for label, stat in stats.items() if label in aliases and aliases[label] not in stats}
    return {**stats, **extra}


def decide(table: str, folder: str) -> list[Decided]:
    """Every claim of ``table`` decided from ``<folder>/<table>.csv`` (outcome None where the
    folder does not hold the table).

    Raises
    ------
    ReportError
        A claim names a metric the table has no column for, or a row the table does not have
        (naming both).
    """
    published = read_table(folder, table)
    refs = reference_rows(table)
    out, swept, known = [], None, None
    for claim in table_claims(table):
        header = _header(table, claim)
        metric_paper = claim.paper_metric or claim.metric.removeprefix("asymmetric/")
        gap, against = paper_gap(claim, {label: v.get(metric_paper, math.nan) for label, v in refs.items()})
        outcome = None
        if published is not None:
            if header not in published.headers:
                raise ReportError(f"the claim '{claim.name(header)}' names the metric '{header}' ({claim.metric}), which "
                                  f"{published.path} has no column for: re-publish the table, or fix the claim in "
                                  f"equipose/report/paper_tables.py.")
            stats = _stats_under_claim_names(table, {label: cols[header] for label, cols in published.ours.items()})
            # a row the table declares (a paper row, a value of its sweep) that ours has not run
            # yet (a sweep still landing): insufficient; a row the table does not know stays an
            # error (a claim's typo)
            if swept is None:  # read once per table
                swept, known = sweep_rows(table), declared_rows(table)
            # "best of" every row: every row of ours and every value of the sweep, so that a best
            # is not decided before the sweep's last row has landed
            labels = [*stats, *(r for r in swept if r not in stats)]
            not_yet = [r for r in (claim.rows[0], *claim.others(labels)) if r not in stats and r in known]
            if not_yet and claim.kind in ("best", "worst") and claim.rows[0] in stats:
                # a best of rows still landing: one refuting row of those run settles it (claims.evaluate)
                stats = {**stats, **{r: Stat(math.nan, math.nan, 0) for r in not_yet}}
                not_yet = []
            if not_yet:
                out.append(Decided(table, claim, header, Outcome("insufficient", why=f"{', '.join(not_yet)} not run yet"),
                                   gap, against))
                continue
            try:
                outcome = evaluate(claim, stats, _yardstick(table, folder, header), header,
                                   samples=_samples(published, table, header), paired=is_paired(table))
            except ReportError as e:
                raise ReportError(f"{published.path} (table {table}): {e}") from None
            for label in claim.rows:  # a row whose jobs started and none finished: not "not run yet"
                started = (published.jobs or {}).get(label, 0)
                if outcome.why and f"{label} not run yet" in outcome.why and started:
                    outcome.why = outcome.why.replace(f"{label} not run yet", f"{label}: 0 of {started} jobs finished")
            runs = _runs(published, claim, header, table)
        out.append(Decided(table, claim, header, outcome, gap, against, runs if published is not None else None))
    if published is not None:  # the table's family: Holm over its decided claims, α split over its looks
        alpha, _ = table_alpha([stat.n for cols in published.ours.values() for stat in cols.values()], declared_seeds(table))
        decide_family([d.outcome for d in out if d.outcome is not None], alpha)
    return out


def declared_seeds(table: str) -> int:
    """The seeds a row of ``table`` is declared with before it runs: an evaluation table's, its
    reference checkpoints' (Table 1's five); every other CPU table's, three."""
    from .claims import DECLARED_SEEDS

    run = PAPER_TABLES[table].get("run")
    return len(run.reference_seeds) if run is not None and run.evaluation else DECLARED_SEEDS


def is_paired(table: str) -> bool:
    """Whether a table's rows are read from the same trained runs (an evaluation table: one
    checkpoint per seed read several ways), so that its claims are tested on per-seed differences."""
    spec = PAPER_TABLES[table]
    run = spec.get("run")
    return bool(spec.get("paired", run is not None and run.evaluation))


def _samples(published: PublishedTable, table: str, header: str) -> dict:
    """``{label: {seed: value}}`` of one column, also under the labels of the table's aliases."""
    aliases = PAPER_TABLES.get(table, {}).get("aliases", {})
    out = {label: cols[header] for label, cols in published.seeds.items() if header in cols}
    out.update({aliases[label]: v for label, v in list(out.items()) if label in aliases and aliases[label] not in out})
    return out


def _runs(published: PublishedTable, claim: Claim, header: str, table: str) -> tuple | None:
    """:attr:`Decided.runs` of an ordering or equality: ``(header, a's seeds, b's seeds)`` with
    each row's ``((seed, value), ...)``; None for a best / worst or without per-seed values."""
    if claim.kind not in ("order", "equal"):
        return None
    aliases = {v: k for k, v in PAPER_TABLES.get(table, {}).get("aliases", {}).items()}
    values = []
    for label in claim.rows[:2]:
        per_seed = published.seeds.get(label, published.seeds.get(aliases.get(label, label), {})).get(header)
        if not per_seed:
            return None
        values.append(tuple(sorted(per_seed.items())))
    return (header, *values)


def decide_folder(folder: str, tables=None) -> list[Decided]:
    """:func:`decide` for every table with claims (or ``tables``), in the order of PAPER_TABLES."""
    return [d for t in (tables or PAPER_TABLES) if PAPER_TABLES[t].get("claims") for d in decide(t, folder)]
