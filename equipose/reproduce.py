"""``python -m equipose.reproduce TABLE [--gpu] [--dry-run]``: re-run one published table from
nothing and rewrite ``results/<table>.{md,csv,png}`` (``make reproduce TABLE=...``).

Every CPU table uses one recipe, ``experiment=cpu_bench`` (README, "The CPU benchmark
setting"; SYMSOL: ``experiment=cpu_bench_symsol1``), with three seeds per row; ``--gpu`` runs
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

__all__ = ["TABLES", "commands", "main"]

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

# table → (sweep, extra overrides of the CPU recipe, extra overrides of the GPU recipe)
TABLES = {
    "methods": ("methods", [], []),
    "parametrization": ("parametrization", [], []),
    "loss": ("loss", [], []),
    "equivariant": ("equivariant", [], []),
    # the demo's per-degree loss weights have L + 1 = 7 entries: every L of this table uses uniform weights
    "lmax": ("lmax", ["lmax=1,2,4,6,8", "loss.weights=uniform"], []),
    "mapper": ("mapper", ["model/mapper=spherical_dense,mlp"], []),  # the recipe's spherical mapper against the MLP
    "seeds": ("seeds", [], []),
    "fewshot": ("fewshot", ["dataset.datamodule.views_per_model=3,5,10,20,50", "method=ours,i2s"], ["method=ours,i2s"]),
    # the evaluation tables (extras of the eval command): on the CPU the flat readout keeps the
    # level-5 grid's Wigner matrix (4.3 GB) instead of recomputing it for every batch, and level 6
    # (18.9 M rotations, 34 GB as a matrix) is left out
    "grid_type": ("grid_type", ["readout.cache_wigner=true"], []),
    "grid_level": ("grid_level", ["readout.level=range(0,6)", "readout.cache_wigner=true"], []),
    "readout": ("readout", ["readout.cache_wigner=true"], []),
    "symsol1_methods": ("methods", [], []),
}
EVAL_TABLES = ("grid_type", "grid_level", "readout")
SYMSOL_RENDER = ["-m", "equipose.render", "symsol", "--out", "data/symsol_64", "--image-size", "64", "--train-views", "1000",
                 "--test-views", "60", "--no-progress"]


def _sweep_folder(task: str, experiment: str, sweep: str, extra: list[str]) -> str:
    from equipose.platform.schema import sweep_id

    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    name = sweep_id(experiment, sweep, extra, task)
    os.environ.pop("EQUIPOSE_SWEEP_ID", None)
    return os.path.join("runs", task, "multirun", name)


def commands(table: str, gpu: bool = False) -> list[list[str]]:
    """The argument lists (after ``python``) that reproduce ``table``, the report last."""
    if table not in TABLES:
        raise ValueError(f"unknown table {table!r}; choose one of {sorted(TABLES)}.")
    sweep, cpu_extra, gpu_extra = TABLES[table]
    experiment = "modelnet10_ablation" if gpu else ("cpu_bench_symsol1" if table == "symsol1_methods" else "cpu_bench")
    if gpu and table == "symsol1_methods":
        experiment = "symsol1"
    extra = cpu_extra
    if gpu:  # the paper's experiments pin no seeds: three, as on the CPU (seeds: its own five)
        extra = gpu_extra + ["trainer=gpu"] + ([] if table in ("seeds", *EVAL_TABLES) else ["seed=0,1,2"])
    if gpu and table == "fewshot":
        experiment = "modelnet10_fewshot"
    if gpu and table == "lmax":
        extra = ["lmax=1,2,3,4,5,6,7,8"] + extra
    out = []
    if table == "symsol1_methods" and not gpu:
        out.append(SYMSOL_RENDER)
    if table in EVAL_TABLES:
        reference = os.path.join("runs", "train", f"{experiment}_reference")
        device = ["trainer=gpu"] if gpu else []
        out.append(["train.py", f"experiment={experiment}", *device, f"hydra.run.dir={reference}"])
        ckpt = os.path.join(reference, "checkpoints", "last.ckpt")
        evals = [f"ckpt_path={ckpt}", f"sweep={sweep}", *extra]
        out.append(["eval.py", "-m", *evals])
        folder = _sweep_folder("eval", None, sweep, evals)
    else:
        out.append(["train.py", "-m", f"experiment={experiment}", f"sweep={sweep}", *extra])
        folder = _sweep_folder("train", experiment, sweep, extra)
    results = "results/gpu" if gpu else "results"
    out.append(["-m", "equipose.report", folder, "--table", table, "--out", results])
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.reproduce", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("table", choices=sorted(TABLES) + ["all"])
    p.add_argument("--gpu", action="store_true", help="the paper's recipe (a machine with a GPU)")
    p.add_argument("--dry-run", action="store_true", help="print the commands only")
    a = p.parse_args(argv)
    tables = sorted(TABLES) if a.table == "all" else [a.table]
    for table in tables:
        for cmd in commands(table, a.gpu):
            print("$ python " + " ".join(cmd), flush=True)
            if not a.dry_run:
                subprocess.run([sys.executable, *cmd], cwd=ROOT, check=True, env={**os.environ, "EQUIPOSE_SWEEP_ID": ""})
    return 0


if __name__ == "__main__":
    sys.exit(main())
