"""Fake multirun folders as train.py -m writes them: per job ``.hydra/config.yaml`` (written at
the start), ``metrics.json`` (at the end: overrides, seed, resolved config, test metrics) and a
``multirun.yaml`` per sweep."""

import json
import os


def metrics(med, acc15=0.4, acc3=0.1, asym=None, loglik=None):
    """Test metrics of one job: the ModelNet10-SO(3) columns (asymmetric ones with ``asym``)."""
    out = {"acc3": acc3, "acc5": 0.2, "acc10": 0.3, "acc15": acc15, "acc30": 0.5, "median_deg": med}
    if asym is not None:
        out.update({"asymmetric/median_deg": asym, "asymmetric/acc30": 0.55})
    if loglik is not None:
        out["loglik"] = loglik
    return out


def config(key, value, seed, **extra):
    """A resolved configuration: the swept value decides the module's head, the seed the data order."""
    cfg = {"seed": seed, "task": "train", "experiment": "cpu_early",
           "dataset": {"name": "modelnet10_synth", "datamodule": {"seed": seed, "render": {"models_version": 1}}},
           "module": {"head": f"head-of-{value}"}, key.replace("/", "_"): value,
           "paths": {"data_dir": "/machine/data"}}
    for dotted, v in extra.items():
        d = cfg
        *parents, last = dotted.split("__")
        for p in parents:
            d = d.setdefault(p, {})
        d[last] = v
    return cfg


def sweep(folder, jobs, key="method", command="experiment=cpu_early sweep=methods", start=1000.0, data_dir="/x", **record):
    """Write a finished sweep: ``jobs`` = [(value, seed, test metrics)]; job n runs from
    ``start + 300 n`` to ``start + 300 n + 240``. ``record``: more metrics.json fields per job
    (a callable of (n, value, seed) or a value), e.g. ``environment``, ``data_fingerprint``,
    ``config`` (a callable). ``data_dir``: the job's ``paths.data_dir=`` override."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "multirun.yaml").write_text("task: train\nhydra:\n  overrides:\n    task:\n"
                                          + "".join(f"    - {o}\n" for o in command.split()))
    for n, (value, seed, test) in enumerate(jobs):
        d = folder / str(n)
        (d / ".hydra").mkdir(parents=True)
        (d / ".hydra" / "config.yaml").write_text("{}")
        data = {"overrides": [f"{key}={value}", f"seed={seed}", f"paths.data_dir={data_dir}"], "seed": seed, "test": test,
                "git_commit": "abc123def4567890", "output_dir": str(d), "config": config(key, value, seed)}
        for k, v in record.items():
            data[k] = v(n, value, seed) if callable(v) else v
        (d / "metrics.json").write_text(json.dumps(data))
        os.utime(d / ".hydra" / "config.yaml", (start + 300 * n, start + 300 * n))
        os.utime(d / "metrics.json", (start + 300 * n + 240, start + 300 * n + 240))
    return folder
