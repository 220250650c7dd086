"""``python -m equipose.reproduce TABLE [--early | --gpu] [--out DIR] [--dry-run]``: re-run one
published table from nothing, rewrite ``<out>/<table>.{md,csv,seeds.csv,png}`` and its records
(``<out>/records/<table>/``), then ``<out>/README.md`` where ``<out>`` has a
``README.template.md`` (``make reproduce TABLE=...``).

A table runs in one of three regimes, and where it goes says which:

- the **CPU tier** (the default; ``results/``): the CPU recipe on version 2 of modelnet10-synth
  (``experiment=cpu_tier``; SYMSOL: ``cpu_tier_symsol1``), the paper's method with the departures
  the CPU forces (``docs/fidelity.md``), three seeds per row;
- the **early-training regime** (``--early``; ``results/early/``): the tables as first measured —
  3 epochs of ``experiment=cpu_early`` (SYMSOL: ``cpu_early_symsol1``) on version 1 of the models,
  with the two departures from the paper named in ``results/early/README.md``; three seeds per
  row, five for the rows whose gap was within their spread over three (a second sweep, pooled by
  the report);
- the **paper's recipe** (``--gpu``; ``results/gpu/``): ResNet-50 at 224², 50 epochs
  (``experiment=modelnet10_ablation``, on ModelNet10-SO(3) or the rendered set when the release
  is absent; ``trainer=gpu``).

The evaluation tables (grid type, grid level, readout) train one reference model and evaluate
its checkpoint under each setting. Sweeps resume: an interrupted command, run again, skips
finished jobs and resumes the unfinished one.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from dataclasses import dataclass

__all__ = ["Table", "TABLES", "commands", "main"]

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))


@dataclass(frozen=True)
class Table:
    """How one published table is made: its sweep, and per regime its experiment and the
    overrides added to the sweep's. ``cpu_*``: the CPU tier (``cpu_experiment`` None: not run on
    the tier); ``early_*``: the early-training regime (``early_experiment`` None: not run there;
    ``early_extra`` None: ``cpu_extra``); ``gpu_*``: the paper's recipe. ``evaluation``: the sweep
    evaluates one reference checkpoint (``eval.py -m``), trained first by ``train.py
    experiment=<experiment>``."""

    sweep: str | None
    cpu_extra: tuple = ()
    gpu_extra: tuple = ("seed=0,1,2",)  # the paper's experiments pin no seeds: three, as on the CPU
    cpu_experiment: str | None = "cpu_tier"
    early_experiment: str | None = "cpu_early"
    early_extra: tuple | None = None
    gpu_experiment: str | None = "modelnet10_ablation"
    evaluation: bool = False
    prepare: tuple = ()  # commands run first (CPU regimes), e.g. rendering a dataset
    # the sweep's name (conf/sweep/<name>.yaml); None: the experiment's own sweep (its seeds)
    # sweeps that add seeds to some rows (complete overrides after experiment= and sweep=), where
    # two rows' gap was within their spread over three seeds; the report pools their folders
    more_seeds: tuple = ()
    early_more_seeds: tuple = ()
    # instead of a sweep: one job of the experiment per (environment variables, threads), with
    # ``cpu_extra``, each its own process in <runs/train/multirun/<experiment>-<sweep>/<i>
    environments: tuple = ()


def _capped(level: str) -> dict:
    """The environment variables that make this CPU compute as one whose SIMD stops at ``level``
    (``avx2``, or ``baseline``: no vector extension past SSE4.2) in torch's kernels, oneDNN's
    convolutions and MKL's matrix products (:data:`equipose.platform.provenance.DISPATCH_VARIABLES`),
    and at ``baseline`` numpy's dispatched targets too (``NPY_DISABLE_CPU_FEATURES``)."""
    if level == "avx2":
        return {"ATEN_CPU_CAPABILITY": "avx2", "ONEDNN_MAX_CPU_ISA": "AVX2", "MKL_ENABLE_INSTRUCTIONS": "AVX2"}
    from numpy._core._multiarray_umath import __cpu_dispatch__

    return {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2",
            "NPY_DISABLE_CPU_FEATURES": " ".join(__cpu_dispatch__)}


# the evaluation tables on the CPU: the flat readout keeps the level-5 grid's Wigner matrix
# (4.3 GB) instead of recomputing it for every batch, and level 6 (18.9 M rotations, 34 GB as a
# matrix) is left out
_CACHE = ("readout.cache_wigner=true",)
# the SYMSOL I set of the CPU tables, rendered at 64² (reused when already rendered so)
_SYMSOL_64 = (("-m", "equipose.render", "symsol", "--out", "data/symsol_64", "--image-size", "64", "--train-views", "1000",
               "--test-views", "60", "--no-progress", "--if-missing"),)
# the real-mesh check's set (make real-meshes): ten meshes of pybullet's wheel (the realmeshes
# extra), 700 + 100 views each at 64² (reused when already rendered from the same meshes so)
_REAL_MESHES_64 = (("-m", "equipose.render.third_party", "data/pybullet_meshes"),
                   ("-m", "equipose.render", "meshes", "data/pybullet_meshes", "--out", "data/real_meshes_64", "--image-size", "64",
                    "--train-views", "700", "--test-views", "100", "--no-progress", "--if-missing"))
TABLES = {
    "methods": Table("methods", early_more_seeds=(("method=ours,fisher", "seed=3,4"),)),
    "parametrization": Table("parametrization", early_more_seeds=(("model/head=wigner,rotmat", "seed=3,4"),)),
    "loss": Table("loss"),
    "equivariant": Table("equivariant"),
    # the early recipe's per-degree loss weights have L + 1 = 7 entries: every L of its table uses
    # uniform weights; the tier's (the paper's reading, 1/(2l+1)²) are defined for every L
    "lmax": Table("lmax", ("lmax=1,2,4,6,8",), ("lmax=1,2,3,4,5,6,7,8", "seed=0,1,2"),
                  early_extra=("lmax=1,2,4,6,8", "loss.weights=uniform")),
    "mapper": Table("mapper", early_extra=("model/mapper=spherical_dense,mlp",),  # the early recipe's mapper against the MLP
                    early_more_seeds=(("model/mapper=spherical_dense,mlp", "seed=3,4"),)),
    "seeds": Table("seeds", gpu_extra=()),  # its own five seeds
    "levers": Table("levers", cpu_experiment=None, gpu_experiment=None),  # the early recipe's levers (conf/lever), not a paper table
    "fewshot": Table("fewshot", ("dataset.datamodule.views_per_model=3,5,10,20,50", "method=ours,i2s"),
                     ("method=ours,i2s", "seed=0,1,2"), gpu_experiment="modelnet10_fewshot"),
    # the same at equal optimizer steps: every row trains the 50-view recipe's steps (not a paper table)
    "fewshot_steps": Table("fewshot", ("dataset.datamodule.views_per_model=3,10,50", "method=ours,i2s"),
                           ("method=ours,i2s", "seed=0,1,2"), cpu_experiment=None,
                           early_experiment="cpu_early_fewshot_steps", gpu_experiment="modelnet10_fewshot"),
    "grid_type": Table("grid_type", _CACHE, (), evaluation=True),
    "grid_level": Table("grid_level", ("readout.level=range(0,6)", *_CACHE), (), evaluation=True),
    "readout": Table("readout", _CACHE, (), evaluation=True),
    # the CPU tier's own tables: how long it trains, the readings of eq. 1's degree weights, and
    # one job in the environments of other CPUs (its own SIMD, AVX2, no SIMD past SSE4.2, 2 threads)
    "convergence": Table("convergence", early_experiment=None, gpu_extra=()),
    "weights": Table("weights", early_experiment=None),
    "spread": Table("spread", ("seed=0", "trainer.max_epochs=3"), early_experiment=None, gpu_experiment=None,
                    environments=(((), 1), (tuple(_capped("avx2").items()), 1), ("baseline", 1), ((), 2))),
    # the tier's recipe on real third-party meshes it was not designed on: three seeds
    "real_meshes": Table(None, cpu_experiment="cpu_tier_real_meshes", early_experiment=None, gpu_experiment=None,
                         prepare=_REAL_MESHES_64),
    "symsol1_methods": Table("methods", cpu_experiment="cpu_tier_symsol1", early_experiment="cpu_early_symsol1",
                             gpu_experiment="symsol1", prepare=_SYMSOL_64),
    # the paper's SYMSOL I table: the Wigner-D loss, the distribution loss and both (loss=mse,dist,joint)
    "symsol1": Table("symsol_loss", cpu_experiment="cpu_tier_symsol1", early_experiment="cpu_early_symsol1",
                     gpu_experiment="symsol1", prepare=_SYMSOL_64, early_more_seeds=(("loss=dist,joint", "seed=3,4"),)),
}
REGIMES = ("tier", "early", "gpu")


def _sweep_folder(task: str, experiment: str | None, sweep: str, extra: list[str]) -> str:
    from equipose.platform.schema import sweep_id

    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    name = sweep_id(experiment, sweep, extra, task)
    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    return os.path.join("runs", task, "multirun", name)


def commands(table: str, regime: str = "tier", out: str | None = None) -> list[list[str]]:
    """The argument lists (after ``python``) that reproduce ``table`` in ``regime`` (one of
    :data:`REGIMES`: the CPU tier, the early-training regime, the paper's recipe on a GPU), the
    report last (and the README after it where ``out`` holds a ``README.template.md``). ``out``:
    where the table is published (default ``results``, ``results/early``, ``results/gpu``). A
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
    target = out or {"tier": "results", "early": "results/early", "gpu": "results/gpu"}[regime]
    out = [list(c) for c in t.prepare] if not gpu else []
    sweep = [f"sweep={t.sweep}"] if t.sweep else []
    if t.environments:
        folder = os.path.join("runs", "train", "multirun", f"{experiment}-{t.sweep}")
        for i, (variables, threads) in enumerate(t.environments):
            variables = _capped(variables) if isinstance(variables, str) else dict(variables)
            out.append([*(f"{k}={v}" for k, v in variables.items()), "train.py", f"experiment={experiment}", *extra,
                        f"threads={threads}", f"hydra.run.dir={os.path.join(folder, str(i))}"])
        folders = [folder]
    elif t.evaluation:
        reference = os.path.join("runs", "train", f"{experiment}_reference")
        out.append(["train.py", f"experiment={experiment}", *device, f"hydra.run.dir={reference}"])
        evals = [f"ckpt_path={os.path.join(reference, 'checkpoints', 'last.ckpt')}", f"sweep={t.sweep}", *extra]
        out.append(["eval.py", "-m", *evals])
        folders = [_sweep_folder("eval", None, t.sweep, evals)]
    else:
        out.append(["train.py", "-m", f"experiment={experiment}", *sweep, *extra])
        folders = [_sweep_folder("train", experiment, t.sweep, extra)]
        for more in more_seeds:
            out.append(["train.py", "-m", f"experiment={experiment}", *sweep, *more])
            folders.append(_sweep_folder("train", experiment, t.sweep, list(more)))
    out.append(["-m", "equipose.report", *folders, "--table", table, "--out", target])
    # results/README.md quotes the tier's tables and the early regime's (results/early/)
    readme = "results" if os.path.normpath(target) == os.path.join("results", "early") else target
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
    p.add_argument("table", choices=sorted(TABLES) + ["all"])
    regime = p.add_mutually_exclusive_group()
    regime.add_argument("--early", action="store_true", help="the early-training regime (3 epochs of experiment=cpu_early)")
    regime.add_argument("--gpu", action="store_true", help="the paper's recipe (a machine with a GPU)")
    p.add_argument("--out", help="publish into this folder (default results/, with --early results/early/, "
                                 "with --gpu results/gpu/)")
    p.add_argument("--dry-run", action="store_true", help="print the commands only")
    a = p.parse_args(argv)
    regime = "gpu" if a.gpu else "early" if a.early else "tier"
    field = {"tier": "cpu_experiment", "early": "early_experiment", "gpu": "gpu_experiment"}[regime]
    tables = sorted(t for t in TABLES if getattr(TABLES[t], field)) if a.table == "all" else [a.table]
    for table in tables:
        try:
            table_commands = commands(table, regime, a.out)
        except ValueError as e:
            p.error(str(e))
        for cmd in table_commands:
            variables = dict(c.split("=", 1) for c in cmd if _is_variable(c))
            cmd = cmd[len(variables):]
            shown = " ".join(f"{k}={v!r}" if " " in v else f"{k}={v}" for k, v in variables.items())
            print("$ " + (shown + " " if shown else "") + "python " + " ".join(cmd), flush=True)
            if not a.dry_run:
                subprocess.run([sys.executable, *cmd], cwd=ROOT, check=True,
                               env={**os.environ, "EQUIPOSE_SWEEP_ID": "", **variables})
    return 0


if __name__ == "__main__":
    sys.exit(main())
