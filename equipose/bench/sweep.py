"""Sweep throughput: jobs per hour of one job at a time with every core, against jobs side by side.

``python -m equipose.bench sweep [--experiment cpu_tier] [--jobs 4] [--train-batches 200]
[--rounds 1] [--override KEY=VALUE ...] [--json]`` runs the same short sweep — ``--jobs`` seeds of
``--experiment``, one epoch of ``--train-batches`` steps each, with its validation and test
passes cut to ``--eval-batches`` batches — twice per round, through ``train.py -m`` as a user
would:

- ``serial``: Hydra's basic launcher, one job at a time, torch's default threads (every core);
- ``parallel``: ``hydra/launcher=parallel`` (Hydra's joblib launcher), ``n_jobs`` jobs at once,
  each with the cores ÷ ``n_jobs`` threads (:mod:`equipose.platform.threads`).

The two run one after the other in every round (interleaved, :mod:`equipose.bench.timing`), each
into a fresh sweep folder under a temporary directory (logger off), on the data the experiment
reads, which must be on disk (rendering it would be timed too). A job's wall time includes its
start, data loading and test, as in a table's sweep. Reported: each launcher's jobs per hour
(median of the rounds, with the range) and the ratio parallel / serial (> 1: parallel is faster).
Run it on an idle machine; the load warning says when it was not.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

from .timing import add_rounds_argument, fmt_range, interleave, ratio, summarize

__all__ = ["add_arguments", "run", "format_report", "LAUNCHERS", "own_threads"]

LAUNCHERS = {"serial": [], "parallel": ["hydra/launcher=parallel"]}
"""The two ways of running a sweep that are compared: Hydra overrides added to the command."""

_REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def own_threads() -> int:
    """Every core: the jobs this bench starts are meant to fill the machine (for the load warning)."""
    from equipose.platform.threads import usable_cores

    return usable_cores()


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--experiment", default="cpu_tier", help="experiment config of the jobs (default: %(default)s)")
    p.add_argument("--jobs", type=int, default=4, help="jobs per sweep: seeds 0 … jobs-1 (default: %(default)s)")
    p.add_argument("--train-batches", type=int, default=200,
                   help="training steps of each job's one epoch (default: %(default)s)")
    p.add_argument("--eval-batches", type=int, default=10,
                   help="validation and test batches of each job (default: %(default)s)")
    p.add_argument("--override", nargs="*", default=[], help="more Hydra overrides for every job")
    add_rounds_argument(p, default=1)


def _command(args: argparse.Namespace, launcher: list[str], folder: str) -> list[str]:
    seeds = ",".join(str(s) for s in range(int(args.jobs)))
    return [sys.executable, os.path.join(_REPO, "train.py"), "-m", f"experiment={args.experiment}", f"seed={seeds}",
            "trainer.max_epochs=1", f"trainer.limit_train_batches={int(args.train_batches)}",
            f"trainer.limit_val_batches={int(args.eval_batches)}", f"trainer.limit_test_batches={int(args.eval_batches)}",
            "trainer.num_sanity_val_steps=0", "logger=none", "callbacks.progress=null", "skip_if_done=false",
            *args.override, *launcher, f"hydra.sweep.dir={folder}"]


def _environment() -> dict:
    env = dict(os.environ)
    for key in ("EQUIPOSE_SWEEP_ID", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):  # each sweep names itself; threads: the launcher's
        env.pop(key, None)
    return env


def _data_root(args: argparse.Namespace) -> str | None:
    from .train import _compose

    cfg = _compose(args.experiment, [o for o in args.override if not o.startswith("hydra")])
    from omegaconf import OmegaConf

    return OmegaConf.select(cfg, "dataset.datamodule.root")


def run(args: argparse.Namespace) -> dict:
    if int(args.jobs) < 2:
        raise ValueError(f"--jobs must be at least 2 (got {args.jobs}): a parallel launcher needs two jobs to overlap.")
    if int(args.train_batches) < 1 or int(args.eval_batches) < 1:
        raise ValueError("--train-batches and --eval-batches must be at least 1.")
    if not os.path.isfile(os.path.join(_REPO, "train.py")):
        raise ValueError(f"train.py is not in {_REPO}: run the sweep bench from a checkout of equipose.")
    root = _data_root(args)
    if root and not os.path.isdir(root):
        raise ValueError(f"the data of experiment={args.experiment} is not on disk ({root}); render it first "
                         f"(a short run renders it: python train.py experiment={args.experiment} trainer.fast_dev_run=true), "
                         f"so that rendering is not timed.")
    work = tempfile.mkdtemp(prefix="equipose-bench-sweep-")
    counter = {"n": 0}

    def launch(name: str):
        def once() -> float:
            counter["n"] += 1
            folder = os.path.join(work, f"{name}-{counter['n']}")
            cmd = _command(args, LAUNCHERS[name], folder)
            t0 = time.perf_counter()
            done = subprocess.run(cmd, cwd=_REPO, env=_environment(), capture_output=True, text=True)
            seconds = time.perf_counter() - t0
            if done.returncode != 0:
                tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-15:])
                raise ValueError(f"the {name} sweep failed (exit {done.returncode}): {' '.join(cmd)}\n{tail}")
            failed = [os.path.join(folder, d) for d in sorted(os.listdir(folder)) if os.path.isfile(os.path.join(folder, d, "failed.json"))]
            if failed:
                raise ValueError(f"the {name} sweep has failed jobs: {', '.join(failed)} (see their failed.json).")
            return seconds
        return once

    seconds = interleave({name: launch(name) for name in LAUNCHERS}, int(args.rounds))
    per_hour = {name: summarize([3600 * int(args.jobs) / s for s in v]) for name, v in seconds.items()}
    from equipose.platform.threads import usable_cores

    return {"experiment": args.experiment, "overrides": list(args.override), "jobs": int(args.jobs),
            "train_batches": int(args.train_batches), "eval_batches": int(args.eval_batches), "rounds": int(args.rounds),
            "cores": usable_cores(), "seconds": {k: summarize(v) for k, v in seconds.items()},
            "jobs_per_hour": per_hour, "parallel_over_serial": ratio(per_hour["parallel"], per_hour["serial"]),
            "folder": work}


def format_report(r: dict) -> str:
    lines = [f"equipose.bench sweep — {r['jobs']} jobs of experiment={r['experiment']} {' '.join(r['overrides'])}"
             f" (1 epoch of {r['train_batches']} steps, {r['eval_batches']} val/test batches) on {r['cores']} cores, "
             f"median of {r['rounds']} round(s) (min–max)",
             f"  {'launcher':<10}{'sweep s':>26}{'jobs/hour':>28}"]
    for name in LAUNCHERS:
        lines.append(f"  {name:<10}{fmt_range(r['seconds'][name], '.0f'):>26}{fmt_range(r['jobs_per_hour'][name], '.1f'):>28}")
    faster = "parallel" if r["parallel_over_serial"] > 1 else "serial"
    lines.append(f"  parallel / serial: {r['parallel_over_serial']:.2f}× jobs per hour — {faster} is faster here")
    return "\n".join(lines)
