"""``results/README.md`` written from ``results/README.template.md`` and the published CSVs.

The template is the hand-written text; every figure in it is a placeholder that this module
fills from a CSV, so that no number of the README is typed by hand:

- ``<!-- glance -->`` (a line of its own) becomes "the results at a glance": a figure
  (``glance.png``: each claim's gap in units of its 95 % interval's half-width, per regime) and a table with, per claim,
  the paper's gap and ours with the verdict in each regime (:data:`REGIMES`) — the
  early-training regime (``results/early/``), the tier on its former defaults (``results/``: the
  spatial S² filter and the unit-block degree weights) and the tier on today's defaults
  (``results/harmonic/``), each "not yet run" until its CSV exists;
- ``<!-- changed -->`` (a line of its own) becomes "which verdicts changed between the regimes":
  of the claims decided in both the early regime and the tier's former defaults (a verdict other
  than insufficient in each), how many changed, a table of them with both gaps, and how many are
  decided in one regime only; ``<!-- changed defaults -->`` the same between the tier's former
  defaults and its new ones;
- ``{early/methods:ours:asymmetric median}`` — a row's mean ± std over seeds in a column of a
  published table (``early/<table>`` the early regime, ``<table>`` the tier, ``paper/<table>`` the
  paper's value, from :data:`~equipose.report.paper_tables.PAPER_TABLES`). Options after ``|``:
  ``mean``, ``std``, ``n`` (seeds), ``seed S`` (one seed's value, from ``<table>.seeds.csv``),
  ``seeds`` (every seed's value, in seed order: "13.8°, 13.1° and 12.2°"),
  a number (decimals), ``abs``. A row ``A minus B`` is the difference of the two means (with
  ``seed S``: of the two rows' values at that seed; with ``within X``, followed by "(within X)"
  or "(more than X)": whether its size is at most X, a rule's bound judged from the numbers;
  with ``within X|says A / B`` as well, the text A where it is, B where it is not, in place of
  the number: the rule's conclusion in words, never typed);
- ``{verdict:early/methods:ours < i2s, asymmetric median}`` — a claim's verdict (its name as
  :meth:`~equipose.report.claims.Claim.name` writes it, the metric by its column header);
- ``{still to run:methods|3}`` — what a tier table lacks for 3 seeds a row (:func:`still_to_run`):
  its rows are the values its sweep file lists, its seeds those of ``<table>.seeds.csv``, so that
  the state of a table still landing is never typed by hand;
- ``{tier tables not yet run}`` — the tables the tier runs that are not published yet on its
  former defaults, ``{new defaults tables not yet run}`` those not re-run yet on the new ones
  (:func:`tier_not_yet_run`).

A tier placeholder (``<table>`` or ``harmonic/<table>``) whose table is not published yet reads
"not yet run"; any other placeholder
that names a table, row, column, seed or claim that does not exist is an error naming it.
"""

from __future__ import annotations

import math
import os
import re

from .errors import ReportError
from .formatting import minus, paper_number, readme_number, readme_unit
from .paper_tables import PAPER_TABLES, reference_rows, table_columns
from .verdicts import decide, read_table, sweep_rows

__all__ = ["render_readme", "write_readme", "fill", "glance_table", "changed_verdicts", "still_to_run", "tier_not_yet_run",
           "REGIMES", "REGIME_LABELS"]

REGIMES = (("early", "early"), ("tier", ""), ("new defaults", "harmonic"))
"""The glance table's regimes, (name, folder under results/): the early-training regime, the tier
on its former defaults (the spatial S² filter, the unit-block degree weights) and the tier on
today's (image2sphere's harmonic filter, the readout's weights), where its tables are re-run."""
# each regime's name in the glance table's header and the figure's legend; _IN: in "decided in ... only"
REGIME_LABELS = {"early": "early", "tier": "tier, former defaults", "new defaults": "tier, new defaults"}
_IN = {"early": "the early regime", "tier": "the tier's former defaults", "new defaults": "its new defaults"}
# the at-a-glance table's order: the claims' weight (the paper's main results first), then the rest
GLANCE_ORDER = ("methods", "pascal_methods", "parametrization", "loss", "symsol1", "symsol1_methods", "equivariant", "mapper", "lmax",
                "fewshot", "grid_type", "grid_level", "readout", "fewshot_steps", "levers")
_PLACEHOLDER = re.compile(r"\{([^{}\n]+)\}")
_NOT_RUN = "not yet run"
# the tier's folders under results/ (its former defaults and its new ones): a placeholder of a table
# not published there yet reads _NOT_RUN
_TIER_FOLDERS = frozenset(folder for name, folder in REGIMES if name != "early")
_NOT_IN_REGIME = "not run in this regime"


def runs_in(table: str, regime: str) -> bool:
    """Whether ``table`` is run in the regime ``early``, ``tier`` (the former defaults) or ``new
    defaults`` (its ``run`` names an experiment there, and for the former defaults was published
    on them: ``Table.former_defaults``; a table without a ``run`` is published from jobs run
    otherwise)."""
    run = PAPER_TABLES[table].get("run")
    if run is None:
        return True
    if regime == "early":
        return bool(run.early_experiment)
    return bool(run.cpu_experiment) and (regime != "tier" or run.former_defaults)


def _split(ref: str) -> tuple[str, str]:
    """``early/methods`` → (folder under results/, table)."""
    folder, _, table = ref.rpartition("/")
    return folder, table


def _table_ref(ref: str, body: str, source: str) -> tuple[str, str]:
    """(folder, table) of a placeholder's table reference, the table checked to be known."""
    folder, table = _split(ref)
    if table not in PAPER_TABLES:
        raise ReportError(f"{source}: the placeholder {{{body}}} names the table {table!r}, not one of {sorted(PAPER_TABLES)}.")
    return folder, table


def _value(results: str, body: str, source: str) -> str:
    parts = body.split("|")
    path, opts = parts[0], [o.strip() for o in parts[1:]]
    try:
        ref, row, header = (p.strip() for p in path.split(":", 2))
    except ValueError:
        raise ReportError(f"{source}: the placeholder {{{body}}} is not {{table:row:column}} or {{verdict:table:claim}}.") from None
    folder, table = _table_ref(ref, body, source)
    digits = next((int(o) for o in opts if o.isdigit()), None)
    if folder == "paper":
        refs = reference_rows(table)
        key = table_columns(table).get(header)
        if row not in refs or key is None or key not in refs[row]:
            raise ReportError(f"{source}: the placeholder {{{body}}}: the paper's {table} table has no value at row {row!r}, "
                              f"column {header!r} (rows: {', '.join(refs)}).")
        return minus(paper_number(refs[row][key], header, digits)) + readme_unit(header)
    published = read_table(os.path.join(results, folder), table)
    if published is None:
        if folder in _TIER_FOLDERS:
            return _NOT_RUN
        raise ReportError(f"{source}: the placeholder {{{body}}} names {os.path.join(folder, table)}.csv, which does not exist.")

    def stat(label):
        if label not in published.ours:
            raise ReportError(f"{source}: the placeholder {{{body}}} names the row {label!r}, which {published.path} does not have "
                              f"(rows: {', '.join(published.ours)}).")
        if header not in published.headers:
            raise ReportError(f"{source}: the placeholder {{{body}}} names the column {header!r}, which {published.path} does not "
                              f"have (columns: {', '.join(published.headers)}).")
        return published.ours[label][header]

    seed = next((o.split()[1] for o in opts if o.startswith("seed ")), None)

    def seed_value(label):
        stat(label)
        values = published.seeds.get(label, {}).get(header, {})
        if seed not in values:
            raise ReportError(f"{source}: the placeholder {{{body}}}: no seed {seed} of row {label!r}, column {header!r} in "
                              f"{published.path[:-4]}.seeds.csv (seeds: {', '.join(values) or 'none'}).")
        return values[seed]

    if " minus " in row:
        a, b = (x.strip() for x in row.split(" minus ", 1))
        # one seed's difference (the same seed of both rows), else the difference of the means
        diff = seed_value(a) - seed_value(b) if seed is not None else stat(a).mean - stat(b).mean
        text = readme_number(header, abs(diff) if "abs" in opts else diff, digits=digits)
        bound = next((o.split()[1] for o in opts if o.startswith("within ")), None)
        says = next((o.removeprefix("says ").split(" / ") for o in opts if o.startswith("says ")), None)
        if says is not None and (bound is None or len(says) != 2):
            raise ReportError(f"{source}: the placeholder {{{body}}}: 'says' takes two texts, 'says <within> / <more than>', "
                              f"after 'within X'.")
        if bound is not None:  # a rule's bound on the size of the difference, judged here
            try:
                limit = float(bound)
            except ValueError:
                raise ReportError(f"{source}: the placeholder {{{body}}}: 'within {bound}' is not a number.") from None
            if says is not None:  # the rule's conclusion in words, in place of the number
                if math.isnan(diff):
                    raise ReportError(f"{source}: the placeholder {{{body}}}: the difference is not a number (a row without "
                                      f"that column's value).")
                return says[0] if abs(diff) <= limit else says[1]
            if not math.isnan(diff):
                text += f" ({'within' if abs(diff) <= limit else 'more than'} {readme_number(header, limit, digits=digits)})"
        return text
    s = stat(row)
    if seed is not None:
        return readme_number(header, seed_value(row), digits=digits)
    if "seeds" in opts:
        values = published.seeds.get(row, {}).get(header, {})
        if not values:
            raise ReportError(f"{source}: the placeholder {{{body}}}: row {row!r}, column {header!r} has no per-seed values in "
                              f"{published.path[:-4]}.seeds.csv: re-publish the table.")
        return _and([readme_number(header, values[k], digits=digits) for k in sorted(values, key=int)])
    if "n" in opts:
        return str(s.n)
    if "std" in opts:
        return readme_number(header, s.std, digits=digits).removesuffix("°")
    return readme_number(header, s.mean, s.std if s.n >= 2 and "mean" not in opts else None, digits=digits)


def _verdict(results: str, body: str, source: str) -> str:
    try:
        _, ref, name = (p.strip() for p in body.split(":", 2))
    except ValueError:
        raise ReportError(f"{source}: the placeholder {{{body}}} is not {{verdict:table:claim}}.") from None
    folder, table = _table_ref(ref, body, source)
    decided = {d.claim.name(d.header): d for d in decide(table, os.path.join(results, folder))}
    if name not in decided:
        raise ReportError(f"{source}: the placeholder {{{body}}} names no claim of the table {table} "
                          f"(its claims: {'; '.join(decided)}).")
    outcome = decided[name].outcome
    if outcome is None:
        if folder in _TIER_FOLDERS:
            return _NOT_RUN
        raise ReportError(f"{source}: the placeholder {{{body}}} names {os.path.join(folder, table)}.csv, which does not exist.")
    return f"**{outcome.verdict}**"


def _and(items: list, last: str = " and ") -> str:
    """``a, b and c`` (``last=", and "``: ``a, b, and c``)."""
    items = [str(i) for i in items]
    return items[0] if len(items) == 1 else f"{', '.join(items[:-1])}{last}{items[-1]}"


def still_to_run(results: str, table: str, seeds: int) -> str:
    """What the tier table ``<results>/<table>.csv`` lacks for ``seeds`` seeds a row, in words:
    e.g. "fisher and laplace (every seed), and seeds 1 and 2 of ours, i2s and ipdf"; "nothing"
    when every row has them.

    The rows are the values the table's sweep file lists (:func:`~equipose.report.verdicts.sweep_rows`;
    the published rows where it lists none), in its order; a row's landed seeds are those of
    ``<table>.seeds.csv`` (any column), and a row lacking ``k`` seeds is missing the ``k`` lowest
    seeds from 0 up that it has not run.
    """
    published = read_table(results, table)
    planned = sweep_rows(table) or (list(published.ours) if published is not None else [])
    if not planned:
        raise ReportError(f"{{still to run:{table}|{seeds}}}: the table {table} names no rows (its sweep file lists none and "
                          f"{os.path.join(results, table)}.csv does not exist).")
    if published is not None and published.ours and not set(planned) & set(published.ours):
        raise ReportError(f"{{still to run:{table}|{seeds}}}: the values its sweep file lists ({', '.join(planned)}) are not "
                          f"the rows of {published.path} ({', '.join(published.ours)}): this placeholder serves tables whose "
                          f"rows are the swept values.")
    landed = {row: set().union(*cols.values()) for row, cols in (published.seeds.items() if published else [])}
    groups: dict = {}
    for row in planned:
        have = landed.get(row, set())
        lack = [s for s in range(seeds + len(have)) if str(s) not in have][: max(0, seeds - len(have))]
        if lack:
            groups.setdefault(tuple(lack), []).append(row)
    if not groups:
        return f"nothing (every row has {seeds} seeds)"
    parts = []
    for lack, rows in sorted(groups.items(), key=lambda g: -len(g[0])):
        who = "every row" if len(rows) == len(planned) else _and(rows)
        if len(lack) == seeds:  # none landed
            parts.append(f"{who} (every seed)")
        else:
            parts.append(f"seed{'s' if len(lack) > 1 else ''} {_and(lack)} of {who}")
    return _and(parts, last=", and ")


def _table_order() -> list[str]:
    """Every table: the glance order first, then the rest in ``PAPER_TABLES``' order."""
    return [*GLANCE_ORDER, *(t for t in PAPER_TABLES if t not in GLANCE_ORDER)]


def tier_not_yet_run(results: str, regime: str = "tier") -> str:
    """The tables the CPU tier runs (their ``run``'s ``cpu_experiment``) that the regime's folder
    under ``results`` has not published (no ``<table>.csv``), in words and in the glance table's
    order: e.g. "loss, lmax and fewshot"; "none" when every one is published. ``regime``: ``tier``
    (``results/``, the former defaults: the tables published on them, ``Table.former_defaults``)
    or ``new defaults`` (``results/harmonic/``: every tier table)."""
    folder = os.path.join(results, dict(REGIMES)[regime])
    missing = [t for t in _table_order() if "run" in PAPER_TABLES[t] and PAPER_TABLES[t]["run"].cpu_experiment
               and runs_in(t, regime) and read_table(folder, t) is None]
    return _and(missing) if missing else "none"


def _still(results: str, body: str, source: str) -> str:
    ref, _, opt = body.removeprefix("still to run:").partition("|")
    folder, table = _table_ref(ref.strip(), body, source)
    if folder or not opt.strip().isdigit():
        raise ReportError(f"{source}: the placeholder {{{body}}} is not {{still to run:<tier table>|<seeds>}} "
                          f"(e.g. {{still to run:methods|3}}).")
    return still_to_run(results, table, int(opt))


def fill(text: str, results: str, source: str = "README.template.md") -> str:
    """Every placeholder of ``text`` (module docstring) filled from the tables under ``results``."""

    def one(m):
        body = m.group(1)
        if body.startswith("verdict:"):
            return _verdict(results, body, source)
        if body.startswith("still to run:"):
            return _still(results, body, source)
        if body == "tier tables not yet run":
            return tier_not_yet_run(results)
        if body == "new defaults tables not yet run":
            return tier_not_yet_run(results, "new defaults")
        return _value(results, body, source)

    return _PLACEHOLDER.sub(one, text)


def _gap_cell(d, interval: bool = True) -> str:
    o = d.outcome
    if o is None:
        return _NOT_RUN
    if o.verdict == "insufficient":
        return f"— ({o.why})"
    return readme_number(d.header, o.gap, signed=True) + (f" ± {readme_number(d.header, o.half_width)}" if interval else "")


def _paper_cell(d) -> str:
    if d.claim.paper is None or math.isnan(d.paper_gap):
        return d.claim.note or "—"
    header = d.header.removeprefix("asymmetric ")  # the paper's figures at their own precision
    return readme_number(header, d.paper_gap, signed=True, digits=4 if header.startswith("Acc") else 2)


def glance_table(results: str) -> tuple[str, list]:
    """The at-a-glance table (markdown) and the decided claims of every regime
    ``[(regime, [Decided, ...]), ...]``."""
    decided = [(name, [d for t in _table_order() if PAPER_TABLES[t].get("claims") for d in decide(t, os.path.join(results, folder))])
               for name, folder in REGIMES]
    header = ["claim", "paper's gap", *(f"{REGIME_LABELS[name]}: {what}" for name, _ in REGIMES for what in ("our gap", "verdict"))]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def verdict_cell(d, folder):
        """The verdict, linked to the table it was computed from (where that table's page exists)."""
        if d.outcome is None:
            return _NOT_RUN
        page = os.path.join(folder, f"{d.table}.md")
        verdict = f"**{d.outcome.verdict}**"
        return f"[{verdict}]({page})" if os.path.isfile(os.path.join(results, page)) else verdict

    shared = {regime: same_runs(claims) for regime, claims in decided}

    def shared_note(i, regime):
        if i not in shared[regime]:
            return ""
        j, how = shared[regime][i]
        return f" ({'the runs of' if how == 'all' else 'shares runs with'} {_claim_label(decided[0][1][j])})"

    def regime_cells(d, folder, regime, i):
        if not runs_in(d.table, regime):
            return [_NOT_IN_REGIME, _NOT_IN_REGIME]
        return [_gap_cell(d), verdict_cell(d, folder) + shared_note(i, regime)]

    for i, row in enumerate(zip(*(claims for _, claims in decided))):
        first = row[0]
        cells = [f"{first.table}: {first.claim.name(first.header)}", _paper_cell(first)]
        for d, (name, folder) in zip(row, REGIMES):
            cells += regime_cells(d, folder, name, i)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines), decided


def _claim_label(d) -> str:
    return f"{d.table}: {d.claim.name(d.header)}"


def same_runs(claims: list) -> dict:
    """``{i: (j, how)}``: claim i of the list compares runs of the earlier claim j —
    ``how = "all"`` when it is the same comparison on the same runs (equal
    :attr:`~equipose.report.verdicts.Decided.runs`: the same column, the same per-seed values of
    both rows, e.g. a row shared from another table's records), ``"some"`` when each of its two
    rows shares seeds with j's (a table that added seeds to a shared row)."""
    out = {}
    for i, d in enumerate(claims):
        if d.outcome is None or d.runs is None:
            continue
        for j in range(i):
            e = claims[j]
            if e.outcome is None or e.runs is None or e.runs[0] != d.runs[0]:
                continue
            if e.runs == d.runs:
                out[i] = (j, "all")
                break
            if all(set(x) & set(y) for x, y in zip(d.runs[1:], e.runs[1:])):
                out.setdefault(i, (j, "some"))
    return out


def _decided(d) -> bool:
    return d.outcome is not None and d.outcome.verdict != "insufficient"


def changed_verdicts(decided: list) -> str:
    """"Which verdicts changed between the regimes" (markdown) from two regimes of
    :func:`glance_table`'s decided claims (``decided[:2]``: the early regime and the tier's former
    defaults; ``decided[1:]``: the former defaults and the new): the claims decided in both (a
    verdict other than insufficient in each), each with both verdicts and gaps and whether it
    changed, and how many are decided in one only."""
    (early_name, early), (tier_name, tier) = decided
    repeats = {regime: same_runs(claims) for regime, claims in decided}
    # a claim that repeats an earlier one's comparison in every regime where it is decided counts once
    def repeat(i, e, t):
        where = [r for r, d in ((early_name, e), (tier_name, t)) if _decided(d)]
        return bool(where) and all(repeats[r].get(i, (None, ""))[1] == "all" for r in where)

    once = [i for i, (e, t) in enumerate(zip(early, tier)) if not repeat(i, e, t)]
    pairs = [(early[i], tier[i]) for i in once]
    both = [(e, t) for e, t in pairs if _decided(e) and _decided(t)]
    only_early = sum(_decided(e) and not _decided(t) for e, t in pairs)
    only_tier = sum(_decided(t) and not _decided(e) for e, t in pairs)
    repeated = len(early) - len(once)
    changed = [(e, t) for e, t in both if e.outcome.verdict != t.outcome.verdict]
    one = (f"{only_early} claim{'s are' if only_early != 1 else ' is'} decided in {_IN[early_name]} only and "
           f"{only_tier} in {_IN[tier_name]} only (its table not published in the other regime, or a row there with fewer than 2 seeds).")
    if repeated:
        one += (f" {repeated} claim{'s' if repeated != 1 else ''} repeat{'' if repeated != 1 else 's'} another's comparison on the "
                f"same runs wherever decided (a row shared between tables) and count{'' if repeated != 1 else 's'} once, with it.")
    if not both:
        return f"No claim is decided in both regimes yet: {one}"
    a, b = REGIME_LABELS[early_name], REGIME_LABELS[tier_name]
    lines = [f"Of the {len(both)} claim{'s' if len(both) != 1 else ''} decided in both regimes, {len(changed)} changed "
             f"verdict. {one}", "",
             f"| claim | {a}: our gap | {a}: verdict | {b}: our gap | {b}: verdict | changed |", "|---|---|---|---|---|---|"]
    for e, t in both:
        lines.append(f"| {e.table}: {e.claim.name(e.header)} | {_gap_cell(e)} | **{e.outcome.verdict}** | {_gap_cell(t)} | "
                     f"**{t.outcome.verdict}** | {'yes' if e.outcome.verdict != t.outcome.verdict else '—'} |")
    return "\n".join(lines)


def render_readme(results: str, template: str | None = None, figure: str | None = "glance.png") -> str:
    """The README's text from ``template`` (default ``<results>/README.template.md``); with
    ``figure`` the at-a-glance figure is written to ``<results>/<figure>``."""
    template = template or os.path.join(results, "README.template.md")
    try:
        with open(template) as f:
            text = f.read()
    except OSError as e:
        raise ReportError(f"{template} cannot be read ({e.strerror}): the README is written from it.") from None
    if any(f"<!-- {k} -->" in text for k in ("glance", "changed", "changed defaults")):
        table, decided = glance_table(results)
        text = text.replace("<!-- changed -->", changed_verdicts(decided[:2]))
        text = text.replace("<!-- changed defaults -->", changed_verdicts(decided[1:]))
    if "<!-- glance -->" in text:
        block = table
        if figure:
            from .figures import glance_chart

            glance_chart(decided, os.path.join(results, figure))
            block = f"![each claim's gap in units of its 95 % interval, per regime]({figure})\n\n{table}"
        text = text.replace("<!-- glance -->", block)
    header = ("<!-- written by `python -m equipose.report --readme` from README.template.md and the tables' CSVs: "
              "edit the template, not this file -->\n")
    return header + fill(text, results, os.path.basename(template))


def write_readme(results: str) -> str:
    """Write ``<results>/README.md`` (:func:`render_readme`); return its path."""
    text = render_readme(results)
    path = os.path.join(results, "README.md")
    try:
        with open(path, "w") as f:
            f.write(text)
    except OSError as e:
        raise ReportError(f"cannot write {path} ({e.strerror}): run it where results/ is writable.") from None
    return path
