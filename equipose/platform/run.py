"""What ``train.py`` and ``eval.py`` do with a composed configuration."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import traceback

import lightning as L
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf, open_dict

from .callbacks import MetricsJson, PredictionsCsv
from .module import PoseModule

__all__ = ["train", "evaluate", "load_module", "run_info"]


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


def _callbacks(cfg: DictConfig, loggers: list, info: dict, out: str) -> list:
    result = []
    for name, c in (cfg.get("callbacks") or {}).items():
        if c is None or (name == "lr_monitor" and not loggers):
            continue  # switched off (callbacks.<name>=null), or Lightning's LearningRateMonitor without a logger
        result.append(instantiate(c))
    return [*result, *_output_callbacks(info, out)]


def _output_callbacks(info: dict, out: str) -> list:
    """``metrics.json`` and ``predictions.csv`` in the run folder (every train and eval run)."""
    return [MetricsJson(os.path.join(out, "metrics.json"), info), PredictionsCsv(os.path.join(out, "predictions.csv"))]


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

    wrapped.__doc__, wrapped.__name__ = fn.__doc__, fn.__name__
    return wrapped


def _resume_path(cfg: DictConfig, out: str) -> str | None:
    """The checkpoint to resume from: ``ckpt_path`` as given (``last`` = this folder's), or with
    ``resume=true`` this folder's ``checkpoints/last.ckpt`` when an earlier attempt left one."""
    last = os.path.join(out, "checkpoints", "last.ckpt")
    if cfg.ckpt_path == "last":
        if not os.path.isfile(last):
            raise FileNotFoundError(f"ckpt_path=last but {last} does not exist; resume inside the killed run's folder "
                                    f"(hydra.run.dir=<run dir>) or start without ckpt_path.")
        return last
    if cfg.ckpt_path is not None:
        return cfg.ckpt_path
    if cfg.resume and os.path.isfile(last):
        print(f"[equipose] resuming from {last} (an earlier attempt of this run; resume=false starts afresh)")
        return last
    return None


@_guard
def train(cfg: DictConfig) -> dict | None:
    """Train, then test the best checkpoint.

    Returns
    -------
    dict
        ``{"val": ..., "test": ...}``: the last validation metrics and the test metrics (class
        means, ``global/*``, ``per_class/<name>/*``), as written to ``metrics.json``.
    """
    out = HydraConfig.get().runtime.output_dir
    metrics_path = os.path.join(out, "metrics.json")
    if cfg.skip_if_done and os.path.isfile(metrics_path):
        with open(metrics_path) as f:
            done = json.load(f)
        if "test" in done:
            print(f"[equipose] {metrics_path} exists: skipping (skip_if_done=false reruns)")
            return {"val": done.get("val", {}), "test": done["test"]}
    L.seed_everything(cfg.seed, workers=True)
    datamodule = instantiate(cfg.dataset.datamodule)
    datamodule.prepare_data()  # renders a missing rendered set; its record names the symmetric classes
    data = {**OmegaConf.to_container(cfg.module.data, resolve=True, enum_to_str=True),
            "image_mode": getattr(datamodule, "image_mode", "RGB")}
    module = instantiate(cfg.module, class_names=_class_names(cfg, datamodule), data=data, _convert_="all",
                         symmetric_classes=getattr(datamodule, "symmetric_classes", None))
    loggers = _loggers(cfg)
    info = run_info(cfg)
    trainer = instantiate(cfg.trainer, logger=loggers or False, callbacks=_callbacks(cfg, loggers, info, out))
    trainer.fit(module, datamodule, ckpt_path=_resume_path(cfg, out), weights_only=True)
    best = getattr(trainer.checkpoint_callback, "best_model_path", None) if trainer.checkpoint_callback else None
    trainer.test(module, datamodule, ckpt_path=best or None, weights_only=True)
    _print_summary(module.test_results, module.class_names, out)
    return {"val": module.val_results, "test": module.test_results}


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
    print(f"[equipose] outputs in {out}: metrics.json, predictions.csv, checkpoints/, plots/, wandb/ "
          f"(offline: `wandb sync {out}/wandb/offline-run-*`)")


def load_module(path: str, **overrides) -> PoseModule:
    """A trained :class:`PoseModule` from a Lightning checkpoint, its weights loaded strictly.

    Parameters
    ----------
    path : str
    **overrides
        Constructor arguments that replace the checkpoint's (``readout``, ``loglik_level``,
        ``class_names``, ``symmetric_classes``, ``data``), e.g. another readout for evaluation.
    """
    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint {path} does not exist.")
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - unpickling errors of any kind mean: not our format
        raise ValueError(f"{path} is not a checkpoint that loads with weights_only=True ({err}).") from err
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "hyper_parameters" not in ckpt:
        raise ValueError(f"{path} is not a Lightning checkpoint of equipose's PoseModule (no state_dict/hyper_parameters).")
    hp = ckpt["hyper_parameters"]
    if hp.get("invert_labels") is False:
        raise ValueError(f"{path} was trained on untransposed labels (invert_labels=false), a convention equipose no "
                         f"longer has: its outputs are not in the network frame of equipose.nn.label_frame. Retrain it.")
    accepted = set(inspect.signature(PoseModule).parameters) - {"optimizer", "scheduler"}
    unknown = sorted(set(overrides) - accepted)
    if unknown:
        raise ValueError(f"load_module: unknown overrides {unknown}; accepted: {sorted(accepted)}.")
    module = PoseModule(**{**{k: hp[k] for k in accepted if k in hp}, **overrides})
    result = module.load_state_dict(ckpt["state_dict"], strict=False)
    if result.missing_keys or result.unexpected_keys:
        raise ValueError(f"{path}: the weights do not match the model its hyperparameters describe (missing keys "
                         f"{result.missing_keys[:8]}, unexpected keys {result.unexpected_keys[:8]}).")
    return module


def _input_overrides(cfg: DictConfig, module: PoseModule) -> dict:
    """The checkpoint's image size, normalisation and channels for the evaluation DataModule,
    except where the command line sets them."""
    given = {o.split("=")[0].lstrip("+~") for o in HydraConfig.get().overrides.task}
    target = get_class(cfg.dataset.datamodule._target_)
    params = inspect.signature(target).parameters
    out = {"image_size": module.model.image_size}
    for key in ("normalize", "channels"):
        if key in params and f"dataset.datamodule.{key}" not in given and module.data.get(key) is not None:
            out[key] = module.data[key]
    return out


def _frames_line(module: PoseModule, cfg: DictConfig) -> str:
    trained = module.data.get("dataset") or "an unnamed dataset"
    frame_t = module.data.get("label_frame", "object_to_camera")
    frame_e = getattr(cfg.dataset.label_frame, "value", cfg.dataset.label_frame)
    return (f"[equipose] checkpoint trained on {trained} (files: {frame_t}), evaluated on {cfg.dataset.name} (files: "
            f"{frame_e}); both loaded as object-to-camera labels, network frame via equipose.nn.label_frame")


@_guard
def evaluate(cfg: DictConfig) -> dict:
    """Test a checkpoint on the configured dataset (also across datasets).

    Writes ``metrics.json`` and ``predictions.csv`` into the run folder and returns the test
    metrics. The image size, normalisation and channels are the checkpoint's unless the command
    line sets them; the readout and the log-likelihood level are this run's.
    """
    probe = load_module(cfg.ckpt_path)
    if cfg.image_size is None:
        with open_dict(cfg):
            cfg.image_size = probe.model.image_size  # every ${image_size} (dataset folder, render settings) follows
    datamodule = instantiate(cfg.dataset.datamodule, **_input_overrides(cfg, probe))
    datamodule.prepare_data()
    names = tuple(cfg.dataset.class_names) if cfg.dataset.class_names != "auto" else probe.class_names
    readout = OmegaConf.to_container(cfg.readout, resolve=True, enum_to_str=True)
    module = load_module(cfg.ckpt_path, readout=readout, loglik_level=cfg.dataset.get("loglik_level"), class_names=names,
                         symmetric_classes=getattr(datamodule, "symmetric_classes", None))
    print(_frames_line(module, cfg))
    out = HydraConfig.get().runtime.output_dir
    info = {**run_info(cfg), "ckpt_path": os.path.abspath(cfg.ckpt_path), "readout": module.readout.config()}
    trainer = instantiate(cfg.trainer, logger=_loggers(cfg) or False, callbacks=_output_callbacks(info, out))
    trainer.test(module, datamodule)
    _print_summary(module.test_results, module.class_names, out)
    return module.test_results
