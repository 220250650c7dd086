"""What a training and an evaluation job build alike: the loggers (an offline wandb run that holds
the whole configuration, grouped by sweep), the callbacks that write the run folder's records,
and which data a DataModule reads.
"""

from __future__ import annotations

import os

from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf

from .callbacks import DegreeFitPlot, MetricsJson, PredictionsCsv
from .ledger import METRICS

__all__ = ["loggers", "finish_loggers", "output_callbacks", "data_roots", "sweep_group", "run_tags", "data_kind",
           "experiment_name"]

PREDICTIONS = "predictions.csv"
DEGREE_FIT = "degree_fit.png"


def data_roots(datamodule) -> tuple:
    """The folders a DataModule reads (``root``, and PASCAL3D+'s synthetic images)."""
    return (getattr(datamodule, "root", None), (getattr(datamodule, "synthetic", None) or {}).get("synthetic_root"))


def data_kind(cfg: DictConfig, datamodule=None) -> dict:
    """Which data a run reads, decided from the data folder itself: ``{"dataset": name,
    "stand_in": bool, "rendered": job or None, "label": str}``. A folder whose ``render.json``
    names a stand-in job (``pascal3d-synth``: procedural models in PASCAL3D+'s layout) is the
    stand-in whatever ``dataset.datamodule.stand_in`` says; ``label`` is what a page or the
    console calls it (``pascal (stand-in: pascal3d-synth)``)."""
    from equipose.render.jobs import read_manifest

    name = str(OmegaConf.select(cfg, "dataset.name"))
    root = getattr(datamodule, "root", None) if datamodule is not None else OmegaConf.select(cfg, "dataset.datamodule.root")
    manifest = read_manifest(root) if root and os.path.isdir(str(root)) else None
    job = (manifest or {}).get("job")
    stand_in = job == "pascal3d-synth"
    return {"dataset": name, "stand_in": stand_in, "rendered": job, "label": f"{name} (stand-in: {job})" if stand_in else name}


def sweep_group(cfg: DictConfig) -> str | None:
    """The sweep a job belongs to (its multirun folder's name), None for a single run."""
    from hydra.core.hydra_config import HydraConfig

    try:
        hc = HydraConfig.get()
    except ValueError:
        return None
    if str(hc.mode) not in ("RunMode.MULTIRUN", "MULTIRUN"):
        return None
    return os.path.basename(os.path.normpath(str(hc.sweep.dir))) or None


def experiment_name(cfg: DictConfig | None = None) -> str | None:
    """The ``experiment=`` of this job's command line (None without one)."""
    from hydra.core.hydra_config import HydraConfig

    try:
        return next((o.split("=", 1)[1] for o in HydraConfig.get().overrides.task if o.startswith("experiment=")), None)
    except ValueError:
        return None


def run_tags(cfg: DictConfig, kind: dict | None = None) -> list[str]:
    """The dashboard's tags of a run: ``experiment:<name>``, ``dataset:<name>``, ``method:<name>``
    (the recipe's method, ``ours``, where none is chosen) and ``stand-in`` for a stand-in's data."""
    tags = [f"experiment:{experiment_name(cfg) or 'none'}", f"dataset:{OmegaConf.select(cfg, 'dataset.name')}",
            f"method:{OmegaConf.select(cfg, 'method', default=None) or 'ours'}"]
    return [*tags, "stand-in"] if kind and kind.get("stand_in") else tags


def loggers(cfg: DictConfig, job_type: str = "train", info: dict | None = None) -> list:
    """The configured Lightning loggers (``logger=none``: none). With ``info`` (the job's record:
    its ``config``, ``data_fingerprint``, ``data`` (:func:`data_kind`) and, for an evaluation,
    ``ckpt_path``), a wandb logger's run is given ``job_type``, the sweep as its ``group``,
    :func:`run_tags`, the data's label in its name, and as its config the job's whole resolved
    configuration with the experiment, the data fingerprint, the stand-in flag and the data's
    label."""
    kind = (info or {}).get("data")
    out = []
    for c in (cfg.get("logger") or {}).values():
        if c is None:
            continue
        if str(c.get("_target_", "")).endswith("WandbLogger"):
            extra = {"job_type": job_type, "group": sweep_group(cfg), "tags": run_tags(cfg, kind)}
            if kind and kind.get("stand_in"):
                extra["name"] = f"{c.get('name')}-stand-in"
            if info is not None:
                extra["config"] = {**info["config"], "data_fingerprint": info["data_fingerprint"], "stand_in": kind["stand_in"],
                                   "data": kind["label"], **({"ckpt_path": info["ckpt_path"]} if "ckpt_path" in info else {}),
                                   "experiment": experiment_name(cfg)}  # wandb.init's
            # built by its class, not instantiate(): the config's nodes hold _target_s of their own
            params = {k: v for k, v in OmegaConf.to_container(c, resolve=True).items() if not k.startswith("_")}
            out.append(get_class(c._target_)(**{**params, **extra}))
        else:
            out.append(instantiate(c))
    return out


def finish_loggers(active: list) -> None:
    """End each logger's run (a wandb run's ``finish``): the next job of a sweep, in the same
    process (the joblib launcher reuses its workers), opens a run of its own."""
    for logger in active:
        experiment = getattr(logger, "_experiment", None)
        if experiment is not None and hasattr(experiment, "finish"):
            experiment.finish()


def output_callbacks(info: dict, out: str) -> list:
    """``metrics.json``, ``predictions.csv`` and (Wigner-D models) ``degree_fit.png`` in the run
    folder (every train and eval run)."""
    return [MetricsJson(os.path.join(out, METRICS), info), PredictionsCsv(os.path.join(out, PREDICTIONS)),
            DegreeFitPlot(os.path.join(out, DEGREE_FIT))]
