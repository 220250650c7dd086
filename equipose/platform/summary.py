"""The end-of-run message: a per-class table of the test metrics and the outputs the run wrote."""

from __future__ import annotations

import glob
import os

from .outputs import METRICS

__all__ = ["print_summary", "run_outputs"]

_OUTPUTS = (METRICS, "predictions.csv", "error_histograms.png", "degree_fit.png", "checkpoints/", "plots/", "csv/", "wandb/")


def run_outputs(out: str) -> list[str]:
    """The outputs of :data:`_OUTPUTS` that exist in the run folder ``out`` (folders with a ``/``;
    a folder only when it holds something)."""
    found = []
    for name in _OUTPUTS:
        path = os.path.join(out, name.rstrip("/"))
        if name.endswith("/") and os.path.isdir(path) and os.listdir(path):
            found.append(name)
        elif not name.endswith("/") and os.path.isfile(path):
            found.append(name)
    return found


def print_summary(metrics: dict, class_names, out: str) -> None:
    """Per-class table of the test metrics, then where the outputs are (only those that exist)."""
    if not metrics:
        return
    cols = ("median_deg", "acc15", "acc30")
    lines = [f"{'class':<14}" + "".join(f"{c:>12}" for c in cols)]
    for name in class_names:
        if f"per_class/{name}/median_deg" in metrics:
            lines.append(f"{name:<14}" + "".join(f"{metrics[f'per_class/{name}/{c}']:>12.3f}" for c in cols))
    lines.append(f"{'class mean':<14}" + "".join(f"{metrics[c]:>12.3f}" for c in cols))
    lines.append(f"{'global':<14}" + "".join(f"{metrics['global/' + c]:>12.3f}" for c in cols))
    if "asymmetric/median_deg" in metrics:
        lines.append(f"{'asymmetric':<14}" + "".join(f"{metrics['asymmetric/' + c]:>12.3f}" for c in cols)
                     + f"   (class mean without the rotationally symmetric classes: {metrics['asymmetric/classes']})")
    print("\n".join(lines))
    outputs = run_outputs(out)
    offline = sorted(glob.glob(os.path.join(out, "wandb", "offline-run-*")))
    sync = f" (offline: `wandb sync {out}/wandb/offline-run-*`)" if offline else ""
    print(f"[equipose] outputs in {out}: {', '.join(outputs) or 'none'}{sync}")
