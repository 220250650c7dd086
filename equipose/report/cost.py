"""Table 1 at equal cost: the asymmetric median, Acc@3 and Acc@15 of ours and image2sphere
against the minutes a run took, from the records of ``convergence_methods`` (each method at 14
and 42 epochs, each budget its own cosine schedule), and the comparison the curves allow at equal
wall-clock time.

``python -m equipose.report.cost results`` writes ``results/methods_cost.{md,csv,png}``. Minutes
a run are the records' ``timing.fit_s`` (training and validation of that run; a shared job's, the
run it copies); the page names the CPUs and thread counts they ran on. The equal-cost claim:
where ours at its longer budget took at least as many minutes a run as image2sphere at its
shorter one, "ours < i2s" on the asymmetric median is tested between those two rows by the
verdict rule's Welch test (:mod:`equipose.report.inference`), a family of one.
"""

from __future__ import annotations

import csv
import glob
import json
import math
import os
import sys
from statistics import mean, stdev

__all__ = ["cost_rows", "equal_cost", "write_cost", "main"]

TABLE = "convergence_methods"
METRICS = {"asymmetric median": "asymmetric/median_deg", "Acc@3": "acc3", "Acc@15": "acc15"}


def _records(results: str) -> list[dict]:
    out = []
    for path in sorted(glob.glob(os.path.join(results, "records", TABLE, "*", "*", "metrics.json"))):
        with open(path) as f:
            out.append(json.load(f))
    if not out:
        raise FileNotFoundError(f"no records under {os.path.join(results, 'records', TABLE)}: publish {TABLE} first.")
    return out


def cost_rows(results: str) -> list[dict]:
    """One row per (method, epochs): seeds, minutes a run (mean, std, each seed's), each metric's
    mean and std and per-seed values, and the CPUs and threads the runs had."""
    groups: dict = {}
    for r in _records(results):
        key = (r["config"].get("method") or "ours", int(r["config"]["trainer"]["max_epochs"]))
        groups.setdefault(key, {})[int(r["seed"])] = r
    rows = []
    for (method, epochs), by_seed in sorted(groups.items(), key=lambda kv: (kv[0][1], kv[0][0] != "ours")):
        seeds = sorted(by_seed)
        minutes = [by_seed[s]["timing"]["fit_s"] / 60 for s in seeds]
        row = {"method": method, "epochs": epochs, "seeds": seeds, "minutes": minutes,
               "cpus": sorted({f"{by_seed[s]['environment'].get('cpu')}, {by_seed[s]['environment'].get('torch_threads')} "
                               f"thread(s)" for s in seeds})}
        for name, key in METRICS.items():
            row[name] = [float(by_seed[s]["test"][key]) for s in seeds]
        rows.append(row)
    return rows


def _ms(values) -> tuple[float, float]:
    return mean(values), (stdev(values) if len(values) > 1 else math.nan)


def equal_cost(rows: list[dict]) -> dict | None:
    """The comparison at equal wall-clock time: ours at the budget whose mean minutes a run are the
    fewest that reach image2sphere's at its shortest budget, against image2sphere there; None
    where no budget of ours costs that much. ``{"ours", "i2s", "test"}`` (the rows and Welch's
    test of "ours < i2s" on the asymmetric median, ours' gap positive where it is lower)."""
    from .inference import welch

    i2s = min((r for r in rows if r["method"] == "i2s"), key=lambda r: r["epochs"], default=None)
    if i2s is None:
        return None
    ours = [r for r in rows if r["method"] == "ours" and mean(r["minutes"]) >= mean(i2s["minutes"])]
    if not ours:
        return None
    ours = min(ours, key=lambda r: mean(r["minutes"]))
    return {"ours": ours, "i2s": i2s, "test": welch(ours["asymmetric median"], i2s["asymmetric median"], lower_is_better=True)}


def write_cost(results: str) -> dict:
    """Write ``<results>/methods_cost.md``, ``.csv`` and ``.png``; returns their paths."""
    from matplotlib.figure import Figure

    rows = cost_rows(results)
    stem = os.path.join(results, "methods_cost")
    with open(stem + ".csv", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["method", "epochs", "seeds", "minutes_mean", "minutes_std",
                    *(f"{m}_{s}" for m in METRICS for s in ("mean", "std"))])
        for r in rows:
            w.writerow([r["method"], r["epochs"], len(r["seeds"]), *(f"{v:.4f}" for v in _ms(r["minutes"])),
                        *(f"{v:.6g}" for m in METRICS for v in _ms(r[m]))])
    fig = Figure(figsize=(10, 3.4))
    axes = fig.subplots(1, 3)
    for ax, name in zip(axes, METRICS):
        for method, marker in (("ours", "o"), ("i2s", "s")):
            points = [r for r in rows if r["method"] == method]
            x = [mean(r["minutes"]) for r in points]
            y = [mean(r[name]) for r in points]
            ax.errorbar(x, y, xerr=[_ms(r["minutes"])[1] for r in points], yerr=[_ms(r[name])[1] for r in points],
                        marker=marker, capsize=3, label=method)
            for r, xi, yi in zip(points, x, y):
                ax.annotate(f"{r['epochs']} ep", (xi, yi), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_xlabel("minutes a run (mean ± std over seeds)", fontsize=8)
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Table 1 against its cost: ours and image2sphere at 14 and 42 epochs", fontsize=10)
    fig.tight_layout()
    fig.savefig(stem + ".png", dpi=110)

    def cell(values, digits):
        m, s = _ms(values)
        return f"{m:.{digits}f}" + (f" ± {s:.{digits}f}" if not math.isnan(s) else "")

    lines = ["# methods_cost", "",
             "Table 1 against its cost: ours and image2sphere at 14 and 42 epochs of the CPU tier (each budget its own "
             "cosine schedule), from the records of [convergence_methods](convergence_methods.md); minutes a run are "
             "the records' training and validation time (`timing.fit_s`). Rebuilt by `python -m equipose.report.cost "
             "results`.", "",
             "| method | epochs | seeds | minutes a run | asymmetric median | Acc@3 | Acc@15 | CPU, threads |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['epochs']} | {len(r['seeds'])} | {cell(r['minutes'], 1)} | "
                     f"{cell(r['asymmetric median'], 2)}° | {cell(r['Acc@3'], 3)} | {cell(r['Acc@15'], 3)} | "
                     f"{'; '.join(r['cpus'])} |")
    lines += ["", f"![the metrics against minutes a run](methods_cost.png)", ""]
    eq = equal_cost(rows)
    if eq is None:
        lines.append("**At equal cost**: no budget of ours took as many minutes a run as image2sphere's shortest; "
                     "the curves allow no comparison at equal wall-clock time yet.")
    else:
        t, o, i = eq["test"], eq["ours"], eq["i2s"]
        verdict = ("holds" if t.gap > 0 else "does not hold") if t.p < 0.05 else "inconclusive"
        lines.append(f"**At equal cost**: ours at {o['epochs']} epochs ({mean(o['minutes']):.1f} min a run) against "
                     f"image2sphere at {i['epochs']} ({mean(i['minutes']):.1f} min a run, fewer): \"ours < i2s\" on the "
                     f"asymmetric median, gap {t.gap:+.2f}° (95 % {t.low:+.2f}° to {t.high:+.2f}°, Welch p {t.p:.3f}, a "
                     f"family of one, {len(o['seeds'])} and {len(i['seeds'])} seeds): **{verdict}**.")
    cpus = sorted({c for r in rows for c in r["cpus"]})
    lines += ["", f"The runs' CPUs and threads: {'; '.join(cpus)} — minutes from runs that shared their machines with "
                  f"other work, so they set the two methods side by side roughly, not a speed figure (docs/benchmarks.md "
                  f"has those); the records name the CPU model only, not whether two runs shared one machine."]
    with open(stem + ".md", "w") as f:
        f.write("\n".join(lines) + "\n")
    return {"md": stem + ".md", "csv": stem + ".csv", "png": stem + ".png"}


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else argv
    results = args[0] if args else "results"
    try:
        paths = write_cost(results)
    except (FileNotFoundError, KeyError) as err:
        print(f"[equipose] error: {err}", file=sys.stderr)
        return 2
    print(f"[equipose] wrote {', '.join(paths.values())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
