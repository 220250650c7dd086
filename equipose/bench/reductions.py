"""The paper's optimizer under each reduction of eq. 1: loss curves and the validation median.

``python -m equipose.bench reductions --case LABEL:OVERRIDES [--case ...] [--reductions
batch_mean,mean,sum] [--steps 200] [--out DIR]`` composes ``conf/train.yaml`` as ``train.py``
would (each case's overrides: an experiment and what makes it fit here, e.g.
``experiment=modelnet10_resnet50,model/backbone=resnet18,image_size=96,dataset.datamodule.root=...``),
and for every reduction of :data:`equipose.nn.losses.REDUCTIONS` trains the platform's
``PoseModule`` from the same initial weights, with the case's own optimizer (the paper's SGD 0.1
with Nesterov momentum 0.9 unless the case says otherwise) for ``--steps`` steps on the case's
training split, in one loop over its DataLoader. It records, per step, eq. 1 per sample averaged
over the batch (the same number whatever the reduction, so that the curves compare) and stops a
run at its first non-finite loss; then the validation split's median error (the module's own
readout). ``--out`` writes ``reductions.json`` and ``reductions.png`` (one panel per case, the
curves of every reduction) there. This is a measurement of training stability, not of speed: it
is what docs/fidelity.md's reading of the paper's optimizer rests on.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import torch

__all__ = ["add_arguments", "run", "format_report", "plot"]

SPEED_SUITE = False  # not timed in interleaved rounds (tests/bench/test_timing.py)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--case", action="append", required=True, metavar="LABEL:OVERRIDES",
                   help="a configuration: its label, ':', and its Hydra overrides separated by commas")
    p.add_argument("--reductions", default="batch_mean,mean,sum", help="loss.reduction values (default: %(default)s)")
    p.add_argument("--steps", type=int, default=200, help="optimizer steps per run (default: %(default)s)")
    p.add_argument("--val-batches", type=int, default=8, help="validation batches read for the median (default: %(default)s)")
    p.add_argument("--threads", type=int, default=None, help="torch intra-op threads (default: torch's)")
    p.add_argument("--out", default=None, help="folder for reductions.json and reductions.png")


def _parse_case(text: str) -> tuple[str, list[str]]:
    if ":" not in text:
        raise ValueError(f"--case {text!r}: write LABEL:OVERRIDES, e.g. 'resnet18@96:experiment=modelnet10_resnet50,"
                         f"model/backbone=resnet18,image_size=96'.")
    label, overrides = text.split(":", 1)
    return label, [o for o in overrides.split(",") if o]


def _train(overrides: list[str], reduction: str, steps: int, val_batches: int) -> dict:
    from hydra.utils import instantiate

    from equipose.data.label_frame import label_to_network
    from equipose.platform.compose import compose_cfg
    from equipose.platform.metrics import RotationErrorMetric

    cfg = compose_cfg([*overrides, f"loss.reduction={reduction}", "dataset.datamodule.num_workers=0"])
    torch.manual_seed(int(cfg.seed))
    datamodule = instantiate(cfg.dataset.datamodule)
    datamodule.prepare_data()
    datamodule.setup("fit")
    names = list(getattr(datamodule, "class_names", None) or cfg.dataset.class_names)
    module = instantiate(cfg.module, class_names=names, _convert_="all").train()
    optimizer = module.configure_optimizers()
    optimizer = optimizer["optimizer"] if isinstance(optimizer, dict) else optimizer
    group = {k: v for k, v in optimizer.param_groups[0].items() if k in ("lr", "momentum", "nesterov", "weight_decay")}
    losses, diverged_at, start = [], None, time.perf_counter()
    batches = iter(())
    for step in range(steps):
        try:
            batch = next(batches)
        except StopIteration:
            batches = iter(datamodule.train_dataloader())
            batch = next(batches)
        labels = label_to_network(module._labels(batch).float())
        out = module.loss(module(batch["img"], batch["cls"]), labels, batch.get("n_equiv"))
        eq1 = float(out.per_sample.detach().mean())
        losses.append(eq1)
        if not (math.isfinite(float(out.loss.detach())) and math.isfinite(eq1)):
            diverged_at = step
            break
        optimizer.zero_grad(set_to_none=True)
        out.loss.backward()
        optimizer.step()
    seconds = time.perf_counter() - start
    median, val_finite = math.nan, None
    if diverged_at is None:
        module.eval()
        metric = RotationErrorMetric(names)
        with torch.no_grad():
            for i, batch in enumerate(datamodule.val_dataloader()):
                if i >= val_batches:
                    break
                raw = module(batch["img"], batch["cls"]).float()
                val_finite = bool(torch.isfinite(raw).all())
                if not val_finite:  # the weights blew up without a non-finite training loss yet
                    break
                metric.update(module.predict_rotations(raw), module._labels(batch), batch["cls"], batch.get("n_equiv"))
        values = metric.compute() if metric.errors else {}
        median = values.get("global/median_deg", math.nan)
    return {"reduction": reduction, "optimizer": {"name": type(optimizer).__name__, **group}, "batch_size": int(cfg.batch_size),
            "image_size": int(cfg.image_size), "backbone": str(cfg.model.backbone), "pretrained": bool(cfg.model.pretrained),
            "losses": losses, "diverged_at": diverged_at, "val_output_finite": val_finite, "val_median_deg": median,
            "seconds": seconds}


def run(args: argparse.Namespace) -> dict:
    from equipose.nn.losses import REDUCTIONS

    if args.threads:
        torch.set_num_threads(args.threads)
    reductions = [r for r in args.reductions.split(",") if r]
    unknown = sorted(set(reductions) - set(REDUCTIONS))
    if unknown:
        raise ValueError(f"--reductions: {unknown} are not reductions of eq. 1; choose from {REDUCTIONS}.")
    if args.steps < 1:
        raise ValueError(f"--steps must be at least 1 (got {args.steps}).")
    cases = [_parse_case(c) for c in args.case]
    result = {"steps": args.steps, "torch_threads": torch.get_num_threads(), "cases": []}
    for label, overrides in cases:
        runs = [_train(overrides, r, args.steps, args.val_batches) for r in reductions]
        result["cases"].append({"label": label, "overrides": overrides, "runs": runs})
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "reductions.json"), "w") as f:
            json.dump(result, f, indent=1)
        plot(result, os.path.join(args.out, "reductions.png"))
    return result


def plot(result: dict, path: str | None = None):
    """One panel per case: eq. 1 (per sample, batch mean) against the step, one line per
    reduction, labelled with its validation median; the y range is that of the runs that stayed
    finite, and a run that diverged is drawn until it leaves that range, its step in the legend."""
    from matplotlib.figure import Figure

    cases = result["cases"]
    fig = Figure(figsize=(4.6 * len(cases), 3.4))
    axes = fig.subplots(1, len(cases), squeeze=False)[0]
    for ax, case in zip(axes, cases):
        stable = [v for r in case["runs"] if r["diverged_at"] is None for v in r["losses"] if math.isfinite(v)]
        low, high = (min(stable), max(stable)) if stable else (None, None)
        for r in case["runs"]:
            finite = [v for v in r["losses"] if math.isfinite(v)]
            end = f"diverged at step {r['diverged_at']}" if r["diverged_at"] is not None else f"val median {r['val_median_deg']:.1f}°"
            ax.plot(range(len(finite)), finite, label=f"{r['reduction']} ({end})")
        if low is not None:
            pad = max(0.05 * (high - low), 0.5)
            ax.set_ylim(low - pad, high + pad)
        ax.set_xlabel("step")
        ax.set_ylabel("eq. 1 per sample (batch mean)")
        run0 = case["runs"][0]
        opt = run0["optimizer"]
        ax.set_title(f"{case['label']}\n{opt['name']} lr {opt.get('lr')}, Nesterov {opt.get('nesterov')}, batch {run0['batch_size']}",
                     fontsize=8)
        ax.legend(fontsize=7)
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=100)
    return fig


def format_report(result: dict) -> str:
    lines = [f"eq. 1 under the configured optimizer, {result['steps']} steps, {result['torch_threads']} threads"]
    lines.append(f"{'case':<22} {'reduction':<11} {'first':>10} {'last':>10} {'diverged':>9} {'val median':>11} {'s':>6}")
    for case in result["cases"]:
        for r in case["runs"]:
            finite = [v for v in r["losses"] if math.isfinite(v)]
            first, last = (finite[0], finite[-1]) if finite else (math.nan, math.nan)
            div = "-" if r["diverged_at"] is None else f"step {r['diverged_at']}"
            if r["diverged_at"] is None and r.get("val_output_finite") is False:
                div = "val NaN"
            lines.append(f"{case['label']:<22} {r['reduction']:<11} {first:>10.4g} {last:>10.4g} {div:>9} "
                         f"{r['val_median_deg']:>10.1f}° {r['seconds']:>6.0f}")
    return "\n".join(lines)
