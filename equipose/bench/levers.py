"""Training-recipe levers: images/s of whole training steps, each lever against the recipe as it is.

``python -m equipose.bench levers [--experiment cpu_early] [--levers none,nchw,...]
[--steps 120] [--warmup 10] [--json]`` composes ``conf/train.yaml`` with ``experiment=<...>
lever=<name>`` for each lever of ``conf/lever`` (as ``train.py`` would), builds its DataModule
(the rendered set, rendered on first use as in training) and ``PoseModule``, and fits it with
Lightning's ``Trainer`` — the lever's own callbacks (EMA) included; no validation, logging or
checkpoints — for ``warmup + steps`` optimizer steps. A callback times the last ``steps`` of them
(data loading included); the warm-up time is reported apart (it holds the compilation of
``lever=compile``; the first round's, before Inductor's cache holds its kernels). Every lever
runs in this one process, in ``--rounds`` interleaved rounds (so that a slow spell of the
machine does not fall on one lever alone); each lever's median over the rounds and their range
are printed, images/s as a ratio of medians to the first lever's (``none``: the recipe as it
is; :mod:`equipose.bench.timing`).

What this does not measure is what a lever does to accuracy: ``python train.py -m
experiment=cpu_early sweep=levers`` trains each to the end (``results/early/levers.md``).
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import sys
import time

import torch

from .timing import interleave, ratio, summarize

__all__ = ["add_arguments", "run", "format_report", "DEFAULT_LEVERS"]

DEFAULT_LEVERS = ("none", "nchw", "compile", "batch32", "batch8", "activation4", "activation8", "ema")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--experiment", default="cpu_early", help="experiment config whose recipe the levers change")
    p.add_argument("--levers", default=",".join(DEFAULT_LEVERS),
                   help="comma-separated conf/lever choices, the first the reference (default: %(default)s)")
    p.add_argument("--override", nargs="*", default=[], help="more Hydra overrides for every lever")
    p.add_argument("--steps", type=int, default=120, help="timed optimizer steps per lever")
    p.add_argument("--warmup", type=int, default=10, help="steps before the timing starts (compilation, allocations)")
    p.add_argument("--rounds", "--repeats", dest="rounds", type=int, default=3,
                   help="rounds over all levers, interleaved so that drift of the machine hits every lever alike; "
                        "each lever's median is reported, with the range (default: %(default)s)")


def _step_clock():
    """A Lightning callback noting the wall-clock time when fitting starts and at the end of
    every training step (``start``, ``ends``)."""
    from lightning.pytorch.callbacks import Callback

    class StepClock(Callback):
        def __init__(self):
            self.start, self.ends = None, []

        def on_train_start(self, trainer, pl_module):
            self.start = time.perf_counter()

        def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
            self.ends.append(time.perf_counter())

    return StepClock()


def _lever_callbacks(cfg, base_keys: set) -> list:
    """The callbacks a lever adds to the recipe's (``cfg.callbacks`` keys not in ``base_keys``)."""
    from hydra.utils import instantiate

    return [instantiate(c) for k, c in (cfg.get("callbacks") or {}).items() if k not in base_keys and c is not None]


def _measure(cfg, base_keys: set, steps: int, warmup: int) -> dict:
    import lightning as L

    from equipose.platform.training import build_training

    L.seed_everything(int(cfg.seed), verbose=False)
    dm, module = build_training(cfg)  # as train.py builds them (a missing rendered set is rendered)
    clock = _step_clock()
    trainer = L.Trainer(accelerator=cfg.trainer.accelerator, devices=1, precision=cfg.trainer.precision,
                        max_steps=warmup + steps, max_epochs=-1,
                        limit_val_batches=0, num_sanity_val_steps=0, logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False,
                        callbacks=[clock, *_lever_callbacks(cfg, base_keys)])
    trainer.fit(module, dm)
    if len(clock.ends) < warmup + steps:
        raise ValueError(f"the training set gave {len(clock.ends)} steps, fewer than --warmup + --steps = {warmup + steps}.")
    batch = int(cfg.batch_size)
    timed = clock.ends[-1] - clock.ends[warmup - 1]  # warmup ≥ 1 (run)
    return {"batch_size": batch, "steps": steps, "seconds": timed, "images_per_second": steps * batch / timed,
            "ms_per_step": 1e3 * timed / steps, "warmup_seconds": clock.ends[warmup - 1] - clock.start}


def run(args: argparse.Namespace) -> dict:
    from .train import _compose

    levers = [s.strip() for s in args.levers.split(",") if s.strip()]
    if not levers:
        raise ValueError("--levers: name at least one conf/lever choice, e.g. --levers none,ema.")
    if args.warmup < 1 or args.steps < 1 or args.rounds < 1:
        raise ValueError("--warmup, --steps and --rounds must be at least 1.")
    base = _compose(args.experiment, ["lever=none", *args.override])
    base_keys = set((base.get("callbacks") or {}).keys())
    configs = {}
    for name in levers:  # every name checked before anything is measured
        try:
            configs[name] = _compose(args.experiment, [f"lever={name}", *args.override])
        except Exception as err:  # noqa: BLE001 - Hydra's "could not find lever/<name>" with the choices
            raise ValueError(f"--levers: {name!r} is not a conf/lever choice ({err}).") from None
    errors: dict[str, str] = {}

    def candidate(name: str, cfg):
        def once() -> dict | None:
            if name in errors:
                return None
            with contextlib.redirect_stdout(sys.stderr):  # rendering progress and Lightning's notes: not the report
                try:
                    return _measure(cfg, base_keys, args.steps, args.warmup)
                except Exception as err:  # noqa: BLE001 - one lever failing (e.g. no C++ compiler for compile) is a result
                    if name == levers[0]:
                        raise
                    errors[name] = repr(err)
                    return None
        return once

    rounds = interleave({name: candidate(name, cfg) for name, cfg in configs.items()}, args.rounds)
    results = {name: {"error": errors[name]} if name in errors else _summary(rounds[name]) for name in configs}
    ref = results[levers[0]]["images_per_second"]
    for r in results.values():
        if "error" not in r:
            ips = r["images_per_second"]
            r["ratio"] = ratio(ips, ref)
            r["ratio_range"] = [ips["min"] / ref["median"], ips["max"] / ref["median"]]
    return {"experiment": args.experiment, "overrides": list(args.override), "reference": levers[0],
            "threads": torch.get_num_threads(), "rounds": args.rounds, "levers": results}


def _summary(rounds: list[dict]) -> dict:
    """One lever's rounds: images/s as a summary (median, range), the medians of ms/step and of
    the timed seconds, the warm-up of the first round (compilation before any cache)."""
    first = rounds[0]
    return {"batch_size": first["batch_size"], "steps": first["steps"],
            "images_per_second": summarize([m["images_per_second"] for m in rounds]),
            "ms_per_step": statistics.median(m["ms_per_step"] for m in rounds),
            "seconds": statistics.median(m["seconds"] for m in rounds), "warmup_seconds": first["warmup_seconds"]}


def format_report(r: dict) -> str:
    lines = [f"equipose.bench levers — experiment {r['experiment']} {' '.join(r['overrides'])}, {r['threads']} threads; "
             f"images/s of whole training steps (data included), median of {r['rounds']} interleaved rounds "
             f"(min–max), ratio of medians to lever={r['reference']}",
             f"  {'lever':<15}{'batch':>6}{'ms/step':>10}{'images/s':>10}{'range':>15}{'ratio':>8}{'warm-up s':>11}"]
    for name, m in r["levers"].items():
        if "error" in m:
            lines.append(f"  {name:<15}failed: {m['error']}")
            continue
        ips = m["images_per_second"]
        lo, hi = ips["min"], ips["max"]
        lines.append(f"  {name:<15}{m['batch_size']:>6}{m['ms_per_step']:>10.1f}{ips['median']:>10.1f}"
                     f"{f'{lo:.0f}–{hi:.0f}':>15}{m['ratio']:>8.2f}{m['warmup_seconds']:>11.1f}")
    return "\n".join(lines)
