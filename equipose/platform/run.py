"""What ``train.py`` and ``eval.py`` do with a composed configuration."""

from __future__ import annotations

import json
import os
import subprocess
import traceback

import lightning as L
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from .callbacks import MetricsJson
from .module import PoseModule

__all__ = ["train", "evaluate", "run_info"]


def _git_commit() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


def run_info(cfg: DictConfig) -> dict:
    """Overrides, seed, git commit and output directory of this job (for metrics.json)."""
    hc = HydraConfig.get()
    return {"overrides": list(hc.overrides.task), "seed": int(cfg.seed), "git_commit": _git_commit(),
            "output_dir": hc.runtime.output_dir, "task": cfg.task, "name": cfg.name}


def _class_names(cfg: DictConfig, datamodule) -> tuple:
    names = cfg.dataset.class_names
    if names == "auto":
        datamodule.setup("fit")
        return tuple(datamodule.class_names)
    return tuple(names)


def _loggers(cfg: DictConfig) -> list:
    return [instantiate(c) for c in (cfg.get("logger") or {}).values() if c is not None]


def _callbacks(cfg: DictConfig, loggers: list, info: dict, metrics_path: str) -> list:
    out = []
    for name, c in (cfg.get("callbacks") or {}).items():
        if c is None or (name == "lr_monitor" and not loggers):
            continue  # switched off (callbacks.<name>=null), or Lightning's LearningRateMonitor without a logger
        out.append(instantiate(c))
    out.append(MetricsJson(metrics_path, info))
    return out


def _readout(cfg: DictConfig) -> dict:
    readout = OmegaConf.to_container(cfg.readout, resolve=True)
    if readout["method"] == "flat":
        readout["grid"] = OmegaConf.to_container(cfg.grid, resolve=True)
    return readout


def _guard(fn):
    """In a multirun, a failing job is reported (``failed.json`` in its folder) and returns
    None so that the other jobs go on; in a single run the error propagates."""

    def wrapped(cfg: DictConfig):
        try:
            return fn(cfg)
        except Exception as err:  # noqa: BLE001
            if HydraConfig.get().mode != RunMode.MULTIRUN:
                raise
            out = HydraConfig.get().runtime.output_dir
            with open(os.path.join(out, "failed.json"), "w") as f:
                json.dump({"error": repr(err), "traceback": traceback.format_exc(), **run_info(cfg)}, f, indent=1)
            print(f"[equipose] job {HydraConfig.get().job.num} failed: {err!r} (details in {out}/failed.json)")
            return None

    return wrapped


@_guard
def train(cfg: DictConfig) -> float | None:
    """Train, then test the best checkpoint; returns the test class-mean median error."""
    out = HydraConfig.get().runtime.output_dir
    metrics_path = os.path.join(out, "metrics.json")
    if cfg.skip_if_done and os.path.isfile(metrics_path):
        with open(metrics_path) as f:
            done = json.load(f)
        if "test" in done:
            print(f"[equipose] {metrics_path} exists: skipping (skip_if_done=false reruns)")
            return done["test"].get("median_deg")
    L.seed_everything(cfg.seed, workers=True)
    datamodule = instantiate(cfg.dataset.datamodule)
    model_cfg = OmegaConf.to_container(cfg.model, resolve=True)
    loss_cfg = OmegaConf.to_container(cfg.loss, resolve=True)
    scheduler = instantiate(cfg.scheduler) if cfg.get("scheduler") else None
    module = PoseModule(model=model_cfg, loss=loss_cfg, class_names=_class_names(cfg, datamodule),
                        optimizer=instantiate(cfg.optimizer), scheduler=scheduler, readout=_readout(cfg),
                        loglik_level=cfg.dataset.get("loglik_level"), invert_labels=bool(cfg.dataset.get("invert_labels", False)))
    loggers = _loggers(cfg)
    info = run_info(cfg)
    trainer = instantiate(cfg.trainer, logger=loggers or False, callbacks=_callbacks(cfg, loggers, info, metrics_path))
    ckpt = cfg.ckpt_path
    if ckpt == "last":
        ckpt = os.path.join(out, "checkpoints", "last.ckpt")
        if not os.path.isfile(ckpt):
            raise FileNotFoundError(f"ckpt_path=last but {ckpt} does not exist; resume inside the killed run's folder "
                                    f"(hydra.run.dir=<run dir>) or start without ckpt_path.")
    trainer.fit(module, datamodule, ckpt_path=ckpt, weights_only=True)
    best = getattr(trainer.checkpoint_callback, "best_model_path", None) if trainer.checkpoint_callback else None
    trainer.test(module, datamodule, ckpt_path=best or None, weights_only=True)
    _print_summary(module.last_test_metrics, module.class_names, out)
    return module.last_test_metrics.get("median_deg")


def _print_summary(metrics: dict, class_names, out: str) -> None:
    """Per-class table of the test metrics and where the outputs are."""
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
    print(f"[equipose] outputs in {out}: metrics.json, checkpoints/, plots/, wandb/ (offline: `wandb sync {out}/wandb/offline-run-*`)")


def load_module(path: str) -> PoseModule:
    """A trained module from a checkpoint; only Lightning checkpoints of :class:`PoseModule`."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint {path} does not exist.")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - unpickling errors of any kind mean: not our format
        raise ValueError(f"{path} is not a checkpoint that loads with weights_only=True ({err}).") from err
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "hyper_parameters" not in ckpt:
        raise ValueError(f"{path} is not a Lightning checkpoint of equipose's PoseModule (no state_dict/hyper_parameters).")
    hp = ckpt["hyper_parameters"]
    module = PoseModule(**{k: hp[k] for k in ("model", "loss", "class_names", "readout", "loglik_level", "invert_labels") if k in hp})
    module.load_state_dict(ckpt["state_dict"], strict=False)
    return module


@_guard
def evaluate(cfg: DictConfig) -> dict:
    """Test a checkpoint on the configured dataset (also across datasets); writes metrics.json."""
    module = load_module(cfg.ckpt_path)
    module.readout_cfg = {**module.readout_cfg, **_readout(cfg)}
    module.loglik_level = cfg.dataset.get("loglik_level")
    datamodule = instantiate(cfg.dataset.datamodule, image_size=module.model.image_size)
    names = tuple(cfg.dataset.class_names) if cfg.dataset.class_names != "auto" else module.class_names
    if names != module.class_names:
        from .metrics import LogLikelihoodMetric, RotationErrorMetric

        module.class_names = names  # cross-dataset: metrics over the evaluated dataset's classes
        module.test_metric, module.test_loglik = RotationErrorMetric(names), LogLikelihoodMetric(names)
    out = HydraConfig.get().runtime.output_dir
    info = {**run_info(cfg), "ckpt_path": os.path.abspath(cfg.ckpt_path)}
    trainer = instantiate(cfg.trainer, logger=_loggers(cfg) or False, callbacks=[MetricsJson(os.path.join(out, "metrics.json"), info)])
    trainer.test(module, datamodule)
    return module.last_test_metrics
