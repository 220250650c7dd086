"""``python -m equipose.reproduce TABLE [--early | --gpu] [--out DIR] [--dry-run]``: re-run one
published table from nothing, rewrite ``<out>/<table>.{md,csv,seeds.csv,png}`` and its records
(``<out>/records/<table>/``), then ``results/README.md`` (for the tier's and the early regime's
folders; another ``<out>``'s README where it has a ``README.template.md``; ``make reproduce
TABLE=...``).

A table runs in one of three regimes, and where it goes says which:

- the **CPU tier** (the default; ``results/``): the CPU recipe on version 2 of
  modelnet10-synth (``experiment=cpu_tier``; SYMSOL: ``cpu_tier_symsol1``), the paper's method
  with the departures the CPU forces (``docs/fidelity.md``), on today's defaults (image2sphere's
  harmonic S² filter, the readout's degree weights), three seeds per row, five for the rows whose
  gap was within their spread over three (a second sweep, ``Table.more_seeds``, pooled by the
  report; a second look, which the verdict rule pays for). The tables of the former defaults (the
  spatial S² filter, the unit-block weights) stay in ``results/former/``, rebuildable from their
  records (``python -m equipose.report --from-records --out results/former``), not re-run here;
- the **early-training regime** (``--early``; ``results/early/``): the tables as first measured —
  3 epochs of ``experiment=cpu_early`` (SYMSOL: ``cpu_early_symsol1``) on version 1 of the models,
  with the two departures from the paper named in ``results/early/README.md``; three seeds per
  row, five for the rows whose gap was within their spread over three (a second sweep, pooled by
  the report);
- the **paper's recipe** (``--gpu``; ``results/gpu/``): ResNet-50 at 224², 50 epochs
  (``experiment=modelnet10_ablation``, on ModelNet10-SO(3) or the rendered set when the release
  is absent; ``trainer=gpu``).

The evaluation tables (grid type, grid level, readout) read Table 1's ours checkpoints (seeds
0–4; shared from Table 1's runs where ``runs/`` holds them) under each setting, each reading
recorded under its checkpoint's seed, so that the rule pairs them. On the CPU a table's training sweep runs two jobs at a time
with one thread each (``hydra/launcher=parallel``, the faster in ``docs/benchmarks.md``). Sweeps
resume: an interrupted command, run again, skips finished jobs and resumes the unfinished one.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys

from equipose.report.paper_tables import PAPER_TABLES
from equipose.report.regimes import RESULTS, regime as _regime
from equipose.report.runs import Table, capped_dispatch

__all__ = ["Table", "TABLES", "REGIMES", "ORDER", "commands", "main"]

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


TABLES = {name: spec["run"] for name, spec in PAPER_TABLES.items() if "run" in spec}
"""Every table ``make reproduce`` runs: its :class:`~equipose.report.runs.Table`, defined once
beside its paper rows and claims (:data:`~equipose.report.paper_tables.PAPER_TABLES`)."""
REGIMES = ("tier", "early", "gpu")
TARGETS = {"tier": _regime("today").path, "early": _regime("early").path, "gpu": _regime("gpu").path}
"""Where each regime's tables are published (``--out`` changes it), from the regime table
(:data:`equipose.report.regimes.REGIMES`: ``tier`` is today's defaults)."""
ORDER = ("convergence", "seeds", "methods", "convergence_methods", "weight_schedule", "pascal_methods", "parametrization", "loss", "symsol1",
         "symsol1_methods",
         "equivariant", "mapper", "lmax", "fewshot", "fewshot_steps", "weights", "converged_weights", "real_meshes", "real_meshes_weights", "levers",
         "grid_type", "grid_level", "grid_level_hierarchical", "readout", "spread")
"""The order in which ``python -m equipose.reproduce all`` runs the tables: first the
convergence table, which chooses the tier's schedule and trains the default's first seeds,
then the 5-trial table (the default's seeds, which every table's default row shares), then
the paper's claims by their weight — Table 1, 3, 4, 6, 5, the mapper, L, the few-shot figure —
and last what measures the platform rather than the paper (every table of :data:`TABLES` is
here: a new table must be given its place)."""


def _sweep_folder(task: str, experiment: str | None, sweep: str, extra: list[str]) -> str:
    from equipose.platform.schema import sweep_id

    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    name = sweep_id(experiment, sweep, extra, task)
    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    return os.path.join("runs", task, "multirun", name)


# the tables share runs: a table's default row (and the 5-trial table's seeds, the evaluation
# tables' reference) is one configuration, trained once and copied into each table's sweep
# (equipose.platform.shared_runs; reuse_runs is not part of a sweep's folder name). Not the spread:
# its jobs are one setting trained again in each environment on purpose
REUSE = "reuse_runs=true"
# a training sweep's job also takes its settings' published record where runs/ has no run of them:
# on a fresh clone a table's new seeds share the rows other tables published. The records are
# those of the folder the table is published in (<out>/records: the regime's own, e.g.
# results/records for the tier). Not an evaluation table's reference, which needs the
# checkpoint a record does not hold
RECORDS = "reuse_records=true"
RECORDS_DIR = "paths.records_dir={}"
# a CPU regime's training sweeps run two jobs at a time, one thread each (Hydra's joblib
# launcher, conf/hydra/launcher/parallel.yaml): docs/benchmarks.md measured more jobs an hour
# so than one job at a time with both cores. Not the evaluation sweeps (each holds a grid's
# Wigner matrix of gigabytes) nor the GPU's (one device). How a sweep runs, not what it computes:
# the sweep's folder and its jobs' records are the same under either launcher
PARALLEL = "hydra/launcher=parallel"


def commands(table: str, regime: str = "tier", out: str | None = None) -> list[list[str]]:
    """The argument lists (after ``python``) that reproduce ``table`` in ``regime`` (one of
    :data:`REGIMES`: the CPU tier, the early-training regime, the paper's recipe on a GPU), the
    report last (and the README after it where ``out`` holds a ``README.template.md``). ``out``:
    where the table is published (default :data:`TARGETS`: ``results``, ``results/early``,
    ``results/gpu``; a training sweep shares the records published there). A
    table of environments (``spread``) starts each of its commands with the environment variables
    of its job (``NAME=value``, as a shell writes them).

    Raises
    ------
    ValueError
        An unknown table or regime, or a table that is not run in ``regime``.
    """
    if table not in TABLES:
        raise ValueError(f"unknown table {table!r}; choose one of {sorted(TABLES)}.")
    if regime not in REGIMES:
        raise ValueError(f"unknown regime {regime!r}; choose one of {list(REGIMES)}.")
    t = TABLES[table]
    gpu = regime == "gpu"
    experiment = {"tier": t.cpu_experiment, "early": t.early_experiment, "gpu": t.gpu_experiment}[regime]
    if experiment is None:
        runs_in = [r for r, e in zip(REGIMES, (t.cpu_experiment, t.early_experiment, t.gpu_experiment)) if e]
        names = {"tier": "the CPU tier (no flag)", "early": "the early-training regime (--early)",
                 "gpu": "the paper's recipe (--gpu)"}
        raise ValueError(f"the table {table} is not run in {names[regime].split(' (')[0]}: it runs in "
                         f"{' and '.join(names[r] for r in runs_in)}.")
    device = ["trainer=gpu"] if gpu else []
    cpu_extra = t.cpu_extra if regime == "tier" or t.early_extra is None else t.early_extra
    extra = [*(t.gpu_extra if gpu else cpu_extra), *device]
    more_seeds = {"tier": t.more_seeds, "early": t.early_more_seeds, "gpu": ()}[regime]
    target = out or TARGETS[regime]
    records = [RECORDS, RECORDS_DIR.format(os.path.join(target, "records"))]
    out = [list(c) for c in t.prepare] if not gpu else []
    sweep = [f"sweep={t.sweep}"] if t.sweep else []
    if t.environments:
        folder = os.path.join("runs", "train", "multirun", f"{experiment}-{t.sweep}")
        for i, (variables, threads) in enumerate(t.environments):
            variables = capped_dispatch(variables) if isinstance(variables, str) else dict(variables)
            out.append([*(f"{k}={v}" for k, v in variables.items()), "train.py", f"experiment={experiment}", *extra,
                        f"threads={threads}", f"hydra.run.dir={os.path.join(folder, str(i))}"])
        folders = [folder]
    elif t.evaluation:
        # Table 1's ours runs (shared where runs/ has them), one checkpoint per seed, each read
        # under every setting of the sweep: the readings pair up by seed
        seeds = (0, 1, 2) if gpu else t.reference_seeds
        reference = os.path.join("runs", "train", "multirun", f"{experiment}_reference")
        out.append(["train.py", "-m", f"experiment={experiment}", "method=ours", f"seed={','.join(map(str, seeds))}", *device,
                    REUSE, f"hydra.sweep.dir={reference}"])
        ckpts = ",".join(os.path.join(reference, str(i), "checkpoints", "last.ckpt") for i in range(len(seeds)))
        evals = [f"ckpt_path={ckpts}", f"sweep={t.sweep}", *extra]
        out.append(["eval.py", "-m", *evals])
        folders = [_sweep_folder("eval", None, t.sweep, evals)]
    else:
        launcher = [] if gpu else [PARALLEL]
        out.append(["train.py", "-m", f"experiment={experiment}", *sweep, *extra, REUSE, *records, *launcher])
        folders = [_sweep_folder("train", experiment, t.sweep, extra)]
        for more in more_seeds:
            out.append(["train.py", "-m", f"experiment={experiment}", *sweep, *more, REUSE, *records, *launcher])
            folders.append(_sweep_folder("train", experiment, t.sweep, list(more)))
    # a re-run replaces the table's records of another sweep (a recipe changed since): --replace
    out.append(["-m", "equipose.report", *folders, "--table", table, "--out", target, "--replace"])
    # results/README.md quotes today's tables (results/) and the earlier regimes' (results/early/, results/former/)
    readme = RESULTS if os.path.normpath(target) in (TARGETS["early"], TARGETS["tier"]) else target
    if os.path.isfile(os.path.join(ROOT, readme, "README.template.md")):
        out.append(["-m", "equipose.report", "--readme", readme])
    return out


def _is_variable(arg: str) -> bool:
    """An environment variable of a command (``NAME=value`` before the script, as a shell writes it)."""
    name = arg.split("=", 1)[0]
    return "=" in arg and name.isupper() and name.replace("_", "").isalnum()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.reproduce", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", choices=sorted(TABLES) + ["all"],
                   help="a table, or all of them in the order of the claims' weight (equipose.reproduce.ORDER)")
    regime = p.add_mutually_exclusive_group()
    regime.add_argument("--early", action="store_true", help="the early-training regime (3 epochs of experiment=cpu_early)")
    regime.add_argument("--gpu", action="store_true", help="the paper's recipe (a machine with a GPU)")
    p.add_argument("--out", help="publish into this folder (default results/, with --early results/early/, "
                                 "with --gpu results/gpu/)")
    p.add_argument("--dry-run", action="store_true", help="print the commands only")
    a = p.parse_args(argv)
    regime = "gpu" if a.gpu else "early" if a.early else "tier"
    field = {"tier": "cpu_experiment", "early": "early_experiment", "gpu": "gpu_experiment"}[regime]
    tables = [t for t in ORDER if getattr(TABLES[t], field)] if a.table == "all" else [a.table]
    for table in tables:
        try:
            table_commands = commands(table, regime, a.out)
        except ValueError as e:
            p.error(str(e))
        for cmd in table_commands:
            leading = next((i for i, c in enumerate(cmd) if not _is_variable(c)), len(cmd))
            variables, cmd = dict(c.split("=", 1) for c in cmd[:leading]), cmd[leading:]
            shown = " ".join(f"{k}={v!r}" if " " in v else f"{k}={v}" for k, v in variables.items())
            print("$ " + (shown + " " if shown else "") + "python " + " ".join(cmd), flush=True)
            if not a.dry_run:
                subprocess.run([sys.executable, *cmd], cwd=ROOT, check=True,
                               env={**os.environ, "EQUIPOSE_SWEEP_ID": "", **variables})
    return 0


if __name__ == "__main__":
    sys.exit(main())
