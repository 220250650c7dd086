"""``python -m equipose.reproduce TABLE [--gpu] [--out DIR] [--dry-run]``: re-run one published
table from nothing, rewrite ``<out>/<table>.{md,csv,seeds.csv,png}`` and its records
(``<out>/records/<table>/``), then ``<out>/README.md`` where ``<out>`` has a
``README.template.md`` (``make reproduce TABLE=...``).

Where a table goes says its regime: ``results/`` (the default) holds the tier's tables,
``results/early/`` the early-training regime's (3 epochs of ``experiment=cpu_bench``; see
``results/early/README.md``), ``results/gpu/`` the paper recipe's (``--gpu``). The CPU
experiments below are the recipes of the tables as they stand (``cpu_bench``: the early regime's);
a table re-run for the tier names the tier's experiment in :data:`TABLES`.

Every CPU table uses one recipe, ``experiment=cpu_bench`` (README, "The CPU benchmark
setting"; SYMSOL: ``experiment=cpu_bench_symsol1``), with three seeds per row, five for the
rows whose gap was within their spread over three (a second sweep, pooled by the report); ``--gpu`` runs
the same sweep with the paper's recipe instead (``experiment=modelnet10_ablation``: ResNet-50 at
224², 50 epochs, on ModelNet10-SO(3) or the rendered set when the release is absent;
``trainer=gpu``). The evaluation tables (grid type, grid level, readout) train one reference
model and evaluate its checkpoint under each setting. Sweeps resume: an interrupted command,
run again, skips finished jobs and resumes the unfinished one.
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
    """How one published table is made: its sweep, and the experiment and extra overrides of the
    CPU and the GPU recipe. ``evaluation``: the sweep evaluates one reference checkpoint
    (``eval.py -m``), trained first by ``train.py experiment=<experiment>``."""

    sweep: str
    cpu_extra: tuple = ()
    gpu_extra: tuple = ("seed=0,1,2",)  # the paper's experiments pin no seeds: three, as on the CPU
    cpu_experiment: str = "cpu_bench"
    gpu_experiment: str = "modelnet10_ablation"
    evaluation: bool = False
    prepare: tuple = ()  # a command run first (CPU recipe), e.g. rendering a dataset
    # CPU sweeps that add seeds to some rows (complete overrides after experiment= and sweep=),
    # where two rows' gap was within their spread over three seeds; the report pools their folders
    more_seeds: tuple = ()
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
_SYMSOL_64 = ("-m", "equipose.render", "symsol", "--out", "data/symsol_64", "--image-size", "64", "--train-views", "1000",
              "--test-views", "60", "--no-progress", "--if-missing")
TABLES = {
    "methods": Table("methods", more_seeds=(("method=ours,fisher", "seed=3,4"),)),
    "parametrization": Table("parametrization", more_seeds=(("model/head=wigner,rotmat", "seed=3,4"),)),
    "loss": Table("loss"),
    "equivariant": Table("equivariant"),
    # the recipe's per-degree loss weights have L + 1 = 7 entries: every L of this table uses uniform weights
    "lmax": Table("lmax", ("lmax=1,2,4,6,8", "loss.weights=uniform"), ("lmax=1,2,3,4,5,6,7,8", "seed=0,1,2")),
    "mapper": Table("mapper", ("model/mapper=spherical_dense,mlp",),  # the recipe's spherical mapper against the MLP
                    more_seeds=(("model/mapper=spherical_dense,mlp", "seed=3,4"),)),
    "seeds": Table("seeds", gpu_extra=()),  # its own five seeds
    "levers": Table("levers"),  # the training-recipe levers (conf/lever), not a paper table
    "fewshot": Table("fewshot", ("dataset.datamodule.views_per_model=3,5,10,20,50", "method=ours,i2s"),
                     ("method=ours,i2s", "seed=0,1,2"), gpu_experiment="modelnet10_fewshot"),
    # the same at equal optimizer steps: every row trains the 50-view recipe's steps (not a paper table)
    "fewshot_steps": Table("fewshot", ("dataset.datamodule.views_per_model=3,10,50", "method=ours,i2s"),
                           ("method=ours,i2s", "seed=0,1,2"), cpu_experiment="cpu_bench_fewshot_steps",
                           gpu_experiment="modelnet10_fewshot"),
    "grid_type": Table("grid_type", _CACHE, (), evaluation=True),
    "grid_level": Table("grid_level", ("readout.level=range(0,6)", *_CACHE), (), evaluation=True),
    "readout": Table("readout", _CACHE, (), evaluation=True),
    # the CPU tier (experiment=cpu_tier): how long it trains, and the readings of eq. 1's degree weights
    "convergence": Table("convergence", cpu_experiment="cpu_tier", gpu_extra=()),
    "weights": Table("weights", cpu_experiment="cpu_tier"),
    # one tier job (seed 0, 3 epochs) in the environments of other machines that this one can
    # stand in for: its own SIMD, AVX2, no SIMD past SSE4.2, and 2 threads instead of 1
    "spread": Table("spread", ("seed=0", "trainer.max_epochs=3"), gpu_extra=(), cpu_experiment="cpu_tier",
                    environments=(((), 1), (tuple(_capped("avx2").items()), 1), ("baseline", 1), ((), 2))),
    "symsol1_methods": Table("methods", cpu_experiment="cpu_bench_symsol1", gpu_experiment="symsol1",
                             prepare=_SYMSOL_64),
    # the paper's SYMSOL I table: the Wigner-D loss, the distribution loss and both (loss=mse,dist,joint)
    "symsol1": Table("symsol_loss", cpu_experiment="cpu_bench_symsol1", gpu_experiment="symsol1", prepare=_SYMSOL_64,
                     more_seeds=(("loss=dist,joint", "seed=3,4"),)),
}


def _sweep_folder(task: str, experiment: str | None, sweep: str, extra: list[str]) -> str:
    from equipose.platform.schema import sweep_id

    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    name = sweep_id(experiment, sweep, extra, task)
    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    return os.path.join("runs", task, "multirun", name)


def commands(table: str, gpu: bool = False, out: str | None = None) -> list[list[str]]:
    """The argument lists (after ``python``) that reproduce ``table``, the report last (and the
    README after it where ``out`` holds a ``README.template.md``). ``out``: where the table is
    published (default ``results``, with ``gpu`` ``results/gpu``). A table of environments
    (``spread``) starts each of its commands with the environment variables of its job
    (``NAME=value``, as a shell writes them)."""
    if table not in TABLES:
        raise ValueError(f"unknown table {table!r}; choose one of {sorted(TABLES)}.")
    t = TABLES[table]
    experiment = t.gpu_experiment if gpu else t.cpu_experiment
    device = ["trainer=gpu"] if gpu else []
    extra = [*(t.gpu_extra if gpu else t.cpu_extra), *device]
    target = out or ("results/gpu" if gpu else "results")
    out = [list(t.prepare)] if t.prepare and not gpu else []
    if t.environments:
        if gpu:
            raise ValueError(f"the table {table} runs on the CPU only: it measures how results move between CPUs.")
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
        out.append(["train.py", "-m", f"experiment={experiment}", f"sweep={t.sweep}", *extra])
        folders = [_sweep_folder("train", experiment, t.sweep, extra)]
        for more in () if gpu else t.more_seeds:
            out.append(["train.py", "-m", f"experiment={experiment}", f"sweep={t.sweep}", *more])
            folders.append(_sweep_folder("train", experiment, t.sweep, list(more)))
    out.append(["-m", "equipose.report", *folders, "--table", table, "--out", target])
    if os.path.isfile(os.path.join(ROOT, target, "README.template.md")):
        out.append(["-m", "equipose.report", "--readme", target])
    return out


def _is_variable(arg: str) -> bool:
    """An environment variable of a command (``NAME=value`` before the script, as a shell writes it)."""
    name = arg.split("=", 1)[0]
    return "=" in arg and name.isupper() and name.replace("_", "").isalnum()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.reproduce", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", choices=sorted(TABLES) + ["all"])
    p.add_argument("--gpu", action="store_true", help="the paper's recipe (a machine with a GPU)")
    p.add_argument("--out", help="publish into this folder (default results/, with --gpu results/gpu/)")
    p.add_argument("--dry-run", action="store_true", help="print the commands only")
    a = p.parse_args(argv)
    tables = sorted(TABLES) if a.table == "all" else [a.table]
    for table in tables:
        for cmd in commands(table, a.gpu, a.out):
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
