"""``results/README.md`` written from ``results/README.template.md`` and the published CSVs.

The template is the hand-written text; every figure in it is a placeholder that this module
fills from a CSV, so that no number of the README is typed by hand:

- ``<!-- glance -->`` (a line of its own) becomes "the results at a glance": a figure
  (``glance.png``: each claim's evidence, ``±(−log10 p̃)``, today's regime) and a table of today's
  claims (``results/``) with the paper's gap, ours with its 95 % interval, the test, the
  Holm-adjusted p and the verdict, "not yet run" until a table's CSV exists;
- ``<!-- changed -->`` (a line of its own) becomes "which verdicts changed between the regimes":
  of the claims decided in both the early regime (``results/early/``) and the tier's former
  defaults (``results/former/``), how many changed and a table of those, and how many are decided
  in one regime only; ``<!-- changed defaults -->`` the same between the former defaults and
  today's (``results/``);
- ``<!-- rule changes -->`` becomes the claims whose verdict the rule of
  :mod:`equipose.report.claims` changed from the former rule's (one Welch interval a claim, no
  multiplicity control: ``results/former_rule_verdicts.csv``), per regime;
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
from .regimes import REGIMES as _REGIME_TABLE
from .verdicts import decide, read_table, sweep_rows

__all__ = ["render_readme", "write_readme", "fill", "glance_table", "changed_verdicts", "rule_changes", "claims_rows",
           "write_claims", "still_to_run", "tier_not_yet_run", "REGIMES", "CLAIMS_CSV", "FORMER_RULE_CSV"]

REGIMES = tuple((r.name, r.folder) for r in _REGIME_TABLE if r.name != "gpu")
"""The CPU regimes, (name, folder under results/), from :data:`equipose.report.regimes.REGIMES`:
today's defaults (the root), the tier's former defaults (``former``) and early training (``early``)."""
_LABELS = {r.name: r.label for r in _REGIME_TABLE}
CLAIMS_CSV = "claims.csv"  # every claim of every regime, under results/
FORMER_RULE_CSV = "former_rule_verdicts.csv"  # the verdicts of the former rule (one Welch interval a claim)
# the at-a-glance table's order: the claims' weight (the paper's main results first), then the rest
GLANCE_ORDER = ("methods", "pascal_methods", "parametrization", "loss", "symsol1", "symsol1_methods", "equivariant", "mapper", "lmax",
                "fewshot", "grid_type", "grid_level", "grid_level_hierarchical", "readout", "fewshot_steps", "levers")
_PLACEHOLDER = re.compile(r"\{([^{}\n]+)\}")
_NOT_RUN = "not yet run"
# the tier's folders under results/ (its former defaults and its new ones): a placeholder of a table
# not published there yet reads _NOT_RUN
_TIER_FOLDERS = frozenset(folder for name, folder in REGIMES if name != "early")


def runs_in(table: str, regime: str) -> bool:
    """Whether ``table`` is run in the regime ``today``, ``former`` or ``early`` (its ``run``
    names an experiment there, and for the former defaults was published on them:
    ``Table.former_defaults``; a table without a ``run`` is published from jobs run otherwise)."""
    run = PAPER_TABLES[table].get("run")
    if run is None:
        return True
    if regime == "early":
        return bool(run.early_experiment)
    return bool(run.cpu_experiment) and (regime != "former" or run.former_defaults)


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


def tier_not_yet_run(results: str, regime: str = "today") -> str:
    """The tables the CPU tier runs (their ``run``'s ``cpu_experiment``) that the regime's folder
    under ``results`` has not published (no ``<table>.csv``), in words and in the glance table's
    order: e.g. "loss, lmax and fewshot"; "none" when every one is published. ``regime``:
    ``today`` (``results/``: every tier table) or ``former`` (``results/former/``: the tables
    published on the former defaults, ``Table.former_defaults``)."""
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
        if body == "tables not yet run":
            return tier_not_yet_run(results)
        if body == "former tables not yet run":
            return tier_not_yet_run(results, "former")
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


def _decided_regimes(results: str) -> list:
    """``[(regime, [Decided, ...]), ...]`` of every CPU regime, the claims in the glance order."""
    return [(name, [d for t in _table_order() if PAPER_TABLES[t].get("claims") for d in decide(t, os.path.join(results, folder))])
            for name, folder in REGIMES]


def _p_cell(o) -> str:
    if o is None or o.verdict == "insufficient" or math.isnan(o.p_adjusted):
        return "—"
    return f"{_p(o.p_adjusted)}" + (f" (α {o.alpha:g})" if o.alpha != 0.05 else "")


def _p(p: float) -> str:
    return "< 0.001" if p < 0.001 else f"{p:.3f}"


def glance_table(results: str) -> tuple[str, list]:
    """The at-a-glance table of today's claims (markdown; ``results/``) and the decided claims of
    every regime ``[(regime, [Decided, ...]), ...]`` (today's first)."""
    decided = _decided_regimes(results)
    name, folder = REGIMES[0]
    header = ["claim", "paper's gap", "our gap, 95 % interval", "test", "Holm p", "verdict"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    shared = same_runs(decided[0][1])
    for i, d in enumerate(decided[0][1]):
        if not runs_in(d.table, name):
            continue
        o = d.outcome
        page = os.path.join(folder, f"{d.table}.md")
        verdict = _NOT_RUN if o is None else f"**{o.verdict}**" + (" (t only)" if o.normality_only else "")
        if o is not None and os.path.isfile(os.path.join(results, page)):
            verdict = f"[{verdict}]({page})"
        if i in shared:
            j, how = shared[i]
            verdict += f" ({'the runs of' if how == 'all' else 'shares runs with'} {_claim_label(decided[0][1][j])})"
        test = "—" if o is None or o.verdict == "insufficient" else o.test + (f", ±{readme_number(d.header, o.margin)}"
                                                                              if not math.isnan(o.margin) else "")
        lines.append(f"| {_claim_label(d)} | {_paper_cell(d)} | {_gap_cell(d)} | {test} | {_p_cell(o)} | {verdict} |")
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
    """"Which verdicts changed between two regimes" (markdown) from two regimes of
    :func:`glance_table`'s decided claims (e.g. the early regime and the former defaults): how many
    claims are decided in both (a verdict other than insufficient in each) and how many of those
    changed, a table of the changed ones with both gaps, and how many are decided in one only."""
    (first_name, first), (second_name, second) = decided
    repeats = {regime: same_runs(claims) for regime, claims in decided}

    # a claim that repeats an earlier one's comparison in every regime where it is decided counts once
    def repeat(i, e, t):
        where = [r for r, d in ((first_name, e), (second_name, t)) if _decided(d)]
        return bool(where) and all(repeats[r].get(i, (None, ""))[1] == "all" for r in where)

    once = [i for i, (e, t) in enumerate(zip(first, second)) if not repeat(i, e, t)]
    pairs = [(first[i], second[i]) for i in once]
    both = [(e, t) for e, t in pairs if _decided(e) and _decided(t)]
    only_first = sum(_decided(e) and not _decided(t) for e, t in pairs)
    only_second = sum(_decided(t) and not _decided(e) for e, t in pairs)
    repeated = len(first) - len(once)
    changed = [(e, t) for e, t in both if e.outcome.verdict != t.outcome.verdict]
    a, b = _LABELS[first_name], _LABELS[second_name]
    one = (f"{only_first} claim{'s are' if only_first != 1 else ' is'} decided in {a} only and "
           f"{only_second} in {b} only (its table not published in the other regime, or a row there with fewer than 2 seeds).")
    if repeated:
        one += (f" {repeated} claim{'s' if repeated != 1 else ''} repeat{'' if repeated != 1 else 's'} another's comparison on the "
                f"same runs wherever decided (a row shared between tables) and count{'' if repeated != 1 else 's'} once, with it.")
    if not both:
        return f"No claim is decided in both regimes yet: {one}"
    lines = [f"Of the {len(both)} claim{'s' if len(both) != 1 else ''} decided in both, {len(changed)} changed verdict. {one}"]
    if changed:
        lines += ["", f"| claim | {a}: our gap | verdict | {b}: our gap | verdict |", "|---|---|---|---|---|"]
        lines += [f"| {_claim_label(e)} | {_gap_cell(e)} | **{e.outcome.verdict}** | {_gap_cell(t)} | **{t.outcome.verdict}** |"
                  for e, t in changed]
    return "\n".join(lines)


def _former_rule(results: str) -> dict:
    """``{(regime, table, claim name): verdict}`` of the former rule, from ``<results>/former_rule_verdicts.csv``."""
    import csv

    path = os.path.join(results, FORMER_RULE_CSV)
    try:
        with open(path, newline="") as f:
            return {(r["regime"], r["table"], r["claim"]): r["verdict"] for r in csv.DictReader(f)}
    except (OSError, KeyError) as e:
        raise ReportError(f"{path} cannot be read as the former rule's verdicts ({e}): restore it from git.") from None


def rule_changes(results: str, decided: list | None = None) -> str:
    """The claims whose verdict the rule changed from the former rule's (markdown): per regime, how
    many of the former rule's decided claims are re-decided, how many changed, and a table of them
    with the test, the p before and after Holm and the α."""
    decided = decided or _decided_regimes(results)
    former = _former_rule(results)
    lines, rows = [], []
    for name, claims in decided:
        seen = changed = 0
        for d in claims:
            before = former.get((name, d.table, d.claim.name(d.header)))
            if before is None or d.outcome is None:
                continue
            seen += 1
            after = d.outcome.verdict
            if after != before:
                changed += 1
                o = d.outcome
                why = "—" if after == "insufficient" else f"{o.test}, p {_p(o.p)}, Holm {_p(o.p_adjusted)}, α {o.alpha:g}"
                rows.append(f"| {_LABELS[name]} | {_claim_label(d)} | {before} | **{after}** | {why} |")
        lines.append(f"{_LABELS[name]}: {changed} of {seen} claims changed verdict.")
    table = ["", "| regime | claim | former rule | this rule | test, p, Holm p, α |", "|---|---|---|---|---|", *rows] if rows else []
    return "\n".join([" ".join(lines), *table])


CLAIMS_COLUMNS = ("regime", "table", "family", "claim", "metric", "gap", "low", "high", "test", "paired", "p", "p_adjusted",
                  "alpha", "margin", "exact_p", "normality_only", "against", "seeds", "verdict", "why")


def claims_rows(results: str, decided: list | None = None) -> list[dict]:
    """Every claim of every CPU regime as a row of :data:`CLAIMS_COLUMNS` (``claims.csv``): the
    family is the table in its regime (Holm within it)."""
    decided = decided or _decided_regimes(results)

    def num(x, digits=6):
        return "" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}g}"

    out = []
    for name, claims in decided:
        for d in claims:
            o = d.outcome
            if o is None:
                continue
            out.append({"regime": name, "table": d.table, "family": f"{name}/{d.table}", "claim": d.claim.name(d.header),
                        "metric": d.claim.metric, "gap": num(o.gap), "low": num(o.low), "high": num(o.high), "test": o.test,
                        "paired": "yes" if o.paired else "no" if o.test else "", "p": num(o.p), "p_adjusted": num(o.p_adjusted),
                        "alpha": num(o.alpha) if o.test else "", "margin": num(o.margin), "exact_p": num(o.exact_p),
                        "normality_only": ("yes" if o.normality_only else "no") if o.test else "", "against": o.against or "",
                        "seeds": " ".join(map(str, o.seeds)), "verdict": o.verdict, "why": o.why})
    return out


def write_claims(results: str, decided: list | None = None) -> str:
    """Write ``<results>/claims.csv`` (:func:`claims_rows`); return its path."""
    import csv

    path = os.path.join(results, CLAIMS_CSV)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CLAIMS_COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(claims_rows(results, decided))
    return path


def render_readme(results: str, template: str | None = None, figure: str | None = "glance.png") -> str:
    """The README's text from ``template`` (default ``<results>/README.template.md``); with
    ``figure`` the at-a-glance figure is written to ``<results>/<figure>``."""
    template = template or os.path.join(results, "README.template.md")
    try:
        with open(template) as f:
            text = f.read()
    except OSError as e:
        raise ReportError(f"{template} cannot be read ({e.strerror}): the README is written from it.") from None
    if any(f"<!-- {k} -->" in text for k in ("glance", "changed", "changed defaults", "rule changes")):
        table, decided = glance_table(results)
        by_name = dict(decided)
        text = text.replace("<!-- changed -->", changed_verdicts([("early", by_name["early"]), ("former", by_name["former"])]))
        text = text.replace("<!-- changed defaults -->", changed_verdicts([("former", by_name["former"]), ("today", by_name["today"])]))
        if "<!-- rule changes -->" in text:
            text = text.replace("<!-- rule changes -->", rule_changes(results, decided))
    if "<!-- glance -->" in text:
        block = table
        if figure:
            from .figures import glance_chart

            glance_chart(decided[:1], os.path.join(results, figure))
            block = f"![each of today's claims: the evidence under the verdict rule]({figure})\n\n{table}"
        text = text.replace("<!-- glance -->", block)
    header = ("<!-- written by `python -m equipose.report --readme` from README.template.md and the tables' CSVs: "
              "edit the template, not this file -->\n")
    return header + fill(text, results, os.path.basename(template))


def write_readme(results: str) -> str:
    """Write ``<results>/README.md`` (:func:`render_readme`), and where its template holds the
    glance (``results/``, the regimes' root) ``<results>/claims.csv`` (:func:`write_claims`);
    return the README's path."""
    text = render_readme(results)
    template = os.path.join(results, "README.template.md")
    if "<!-- glance -->" in open(template).read():
        write_claims(results)
    path = os.path.join(results, "README.md")
    try:
        with open(path, "w") as f:
            f.write(text)
    except OSError as e:
        raise ReportError(f"cannot write {path} ({e.strerror}): run it where results/ is writable.") from None
    return path
