"""Multirun job folders as the report reads them (the tests of aggregate, publish and figures)."""

import json
import os


def job(folder, n, overrides, test=None, failed=False):
    d = folder / str(n)
    d.mkdir(parents=True)
    if failed:
        (d / "failed.json").write_text(json.dumps({"error": "boom", "overrides": overrides}))
    else:
        (d / "metrics.json").write_text(json.dumps({"overrides": overrides, "test": test or {}}))


def write_sweep(folder, rows):
    """A finished multirun: multirun.yaml, and per job .hydra/config.yaml (start) and metrics.json (end)."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n    - experiment=cpu_early\n    - sweep=methods\n")
    for n, (method, seed, test) in enumerate(rows):
        job(folder, n, [f"method={method}", f"seed={seed}"], test)
        d = folder / str(n)
        (d / ".hydra").mkdir()
        (d / ".hydra" / "config.yaml").write_text("{}")
        os.utime(d / ".hydra" / "config.yaml", (1000.0 + 300 * n, 1000.0 + 300 * n))
        os.utime(d / "metrics.json", (1240.0 + 300 * n, 1240.0 + 300 * n))  # each job 240 s
        data = json.loads((d / "metrics.json").read_text())
        (d / "metrics.json").write_text(json.dumps({**data, "git_commit": "abc123def4567890", "seed": seed}))
        os.utime(d / "metrics.json", (1240.0 + 300 * n, 1240.0 + 300 * n))


def metrics_of(med, acc3=0.1, asym=None):
    out = {"acc3": acc3, "acc5": 0.2, "acc10": 0.3, "acc15": 0.4, "acc30": 0.5, "median_deg": med}
    if asym is not None:
        out.update({"asymmetric/median_deg": asym, "asymmetric/acc30": 0.55})
    return out
