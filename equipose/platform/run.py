"""What ``train.py`` and ``eval.py`` do with a composed configuration."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import time
import traceback

import lightning as L
import torch
from lightning.pytorch.callbacks import WeightAveraging
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf, open_dict

from .callbacks import MetricsJson, PredictionsCsv
from .module import DATA_DEFAULTS, PoseModule
from .outputs import AtomicCheckpointIO, RunLock, RunLockedError, atomic_write_text, config_differences, config_fingerprint

__all__ = ["train", "evaluate", "load_module", "read_checkpoint", "run_info", "resolved_config", "FinishedRunError"]


def _git(*args: str) -> str | None:
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True, check=True,
                              cwd=os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


# the code this process runs: read when equipose.platform.run is imported (once per sweep, whose
# jobs share the process), with whether tracked files differed from that commit then
_CODE_COMMIT = _git("rev-parse", "HEAD")
_CODE_DIRTY = None if _CODE_COMMIT is None else bool(_git("status", "--porcelain", "--untracked-files=no"))


def run_info(cfg: DictConfig) -> dict:
    """Overrides, seed, git commit of the running code (and whether the tracked files had
    uncommitted changes when it was loaded) and output directory of this job (for metrics.json)."""
    hc = HydraConfig.get()
    return {"overrides": list(hc.overrides.task), "seed": int(cfg.seed), "git_commit": _CODE_COMMIT, "git_dirty": _CODE_DIRTY,
            "output_dir": hc.runtime.output_dir, "task": cfg.task, "name": cfg.name}


def resolved_config(cfg: DictConfig) -> dict:
    """The job's configuration resolved to plain values (without the ``hydra`` node), with the
    run's folders written as ``<output_dir>``, ``<data_dir>``, ``<log_dir>``, ``<root_dir>`` so that
    moving them does not change the fingerprint."""
    out = {k: (OmegaConf.to_container(cfg[k], resolve=True, enum_to_str=True) if OmegaConf.is_config(cfg[k]) else cfg[k])
           for k in cfg if k != "hydra"}
    out = {k: getattr(v, "value", v) for k, v in out.items()}
    paths = out.get("paths") or {}
    text = json.dumps(out, default=str)
    for key in ("output_dir", "data_dir", "log_dir", "root_dir"):  # longest first is not needed: each is a full prefix
        if paths.get(key):
            text = text.replace(json.dumps(str(paths[key]))[1:-1], f"<{key}>")
    return json.loads(text)


def _write_hydra_files(cfg: DictConfig, out: str) -> None:
    """``<run>/.hydra/{config,overrides,hydra}.yaml`` — written by equipose once a run passes its
    checks (``hydra.output_subdir`` is off), so that a refused re-run leaves a finished run's
    record as it was."""
    folder = os.path.join(out, ".hydra")
    body = OmegaConf.create({k: cfg[k] for k in cfg if k != "hydra"})
    atomic_write_text(os.path.join(folder, "config.yaml"), OmegaConf.to_yaml(body))
    hc = HydraConfig.get()
    atomic_write_text(os.path.join(folder, "overrides.yaml"), OmegaConf.to_yaml(OmegaConf.create(list(hc.overrides.task))))
    atomic_write_text(os.path.join(folder, "hydra.yaml"), OmegaConf.to_yaml(OmegaConf.create({"hydra": hc})))


class FinishedRunError(ValueError):
    """The output folder holds a finished run of other settings (nothing is written there)."""


def _check_finished(cfg: DictConfig, metrics_path: str, fingerprint: str, config: dict) -> tuple[bool, dict | None]:
    """Whether this folder holds a finished run, and its results when it ran this configuration
    (skip); an error naming the differing keys when it ran another (unless ``skip_if_done=false``)."""
    if not os.path.isfile(metrics_path):
        return False, None
    with open(metrics_path) as f:
        done = json.load(f)
    if "test" not in done:
        return False, None
    if not cfg.skip_if_done:
        print(f"[equipose] skip_if_done=false: re-running over the finished run in {os.path.dirname(metrics_path)}")
        return True, None
    diff = config_differences(done["config"], config) if "config" in done else None
    # the same settings: the same fingerprint, or — a record written when the fingerprint left out
    # fewer keys (NEW_KEY_DEFAULTS) — no difference between the recorded and the present configuration
    if done.get("config_fingerprint") == fingerprint or diff == {}:
        print(f"[equipose] {metrics_path} exists: skipping (skip_if_done=false reruns)")
        return True, {"val": done.get("val", {}), "test": done["test"]}
    if diff is None:
        raise ValueError(f"{metrics_path} holds a finished run without a configuration record, so it cannot be told "
                         f"whether it ran these settings; pass skip_if_done=false to re-run it there, or choose another folder.")
    listed = "; ".join(f"{k}: {a!r} there, {b!r} now" for k, (a, b) in list(diff.items())[:12])
    raise FinishedRunError(f"{os.path.dirname(metrics_path)} holds a finished run with other settings ({listed}). Nothing was "
                     f"changed there. Run elsewhere (hydra.run.dir=..., or sweep_tag=... for a sweep) or pass "
                     f"skip_if_done=false to replace it.")


def _check_values(cfg: DictConfig) -> None:
    """Values checked before any data is touched or rendered: ``image_size`` ≥ 16, ``lmax`` ≥ 1,
    and numeric optimizer and scheduler settings (``optimizer.lr=abc`` fails here instead of
    inside ``fit``)."""
    import dataclasses

    from .schema import DatasetSchema, LossSchema, ModelSchema, ReadoutSchema

    for group, schema in (("dataset", DatasetSchema), ("loss", LossSchema), ("readout", ReadoutSchema), ("model", ModelSchema)):
        node = cfg.get(group)
        if node is None:
            continue
        known = {f.name for f in dataclasses.fields(schema)}
        unknown = sorted(set(node.keys()) - known)
        if unknown:  # Hydra's `+key=value` adds keys even to typed groups
            raise ValueError(f"unknown key(s) {unknown} in `{group}` (added with '+'?); `{group}` takes {sorted(known)}.")
    size = cfg.get("image_size")
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 16):
        raise ValueError(f"`image_size` must be an integer ≥ 16 (the backbones halve it 2–5 times), got {size!r}.")
    lmax = OmegaConf.select(cfg, "model.lmax")
    if lmax is not None and lmax < 1:
        raise ValueError(f"`lmax` must be ≥ 1, got {lmax}: at L = 0 every rotation scores the same.")
    for group in ("optimizer", "scheduler"):
        node = cfg.get(group) or {}
        for key, value in node.items():
            if key.startswith("_") or key in ("nesterov", "amsgrad", "foreach", "maximize", "fused", "capturable",
                                               "differentiable", "decoupled_weight_decay", "anneal_strategy",
                                               "cycle_momentum", "three_phase"):
                continue
            if key == "total_steps" and value is None:  # one-cycle: filled in from the Trainer
                continue
            values = value if OmegaConf.is_list(value) else [value]
            for v in values:
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise ValueError(f"`{group}.{key}` must be a number, got {v!r}.")
                if key in ("lr", "weight_decay", "momentum", "eps") and v < 0:
                    raise ValueError(f"`{group}.{key}` must be ≥ 0, got {v!r}.")


def _check_splits(cfg: DictConfig, datamodule, stages=("train", "test")) -> None:
    """Every split a run needs holds items, before any training."""
    datamodule.setup("fit")
    for stage in stages:
        split = getattr(datamodule, f"{stage}_set", None)
        if split is not None and len(split) == 0:
            root = getattr(datamodule, "root", "?")
            raise ValueError(f"the {stage} split of dataset {cfg.dataset.name} (root {root}) is empty; check the folder "
                             f"(dataset.datamodule.root=...) and its selection options (classes, views_per_model, shapes).")


def _skipped(datamodule) -> dict:
    """Items each split's dataset skipped, by reason (PASCAL3D+ records, invalid quaternions)."""
    out = {}
    for stage in ("train", "test"):
        ds = getattr(datamodule, f"{stage}_set", None)
        while ds is not None and hasattr(ds, "dataset") and not hasattr(ds, "skipped"):
            ds = ds.dataset
        counts = getattr(ds, "skipped", None)
        if counts:
            out[stage] = dict(counts) if isinstance(counts, dict) else {"invalid quaternion": int(counts)}
    return out


def _class_names(cfg: DictConfig, datamodule) -> tuple:
    names = cfg.dataset.class_names
    if names == "auto":
        datamodule.setup("fit")
        return tuple(datamodule.class_names)
    return tuple(names)


def build_training(cfg: DictConfig) -> tuple:
    """The DataModule (its data prepared — a missing rendered set is rendered, and its record
    names the symmetric classes — and its splits checked) and the ``PoseModule`` of a training
    configuration, as ``train.py`` builds them."""
    datamodule = instantiate(cfg.dataset.datamodule)
    datamodule.prepare_data()
    _check_splits(cfg, datamodule)
    data = {**OmegaConf.to_container(cfg.module.data, resolve=True, enum_to_str=True),
            "image_mode": getattr(datamodule, "image_mode", "RGB")}
    module = instantiate(cfg.module, class_names=_class_names(cfg, datamodule), data=data, _convert_="all",
                         symmetric_classes=getattr(datamodule, "symmetric_classes", None))
    return datamodule, module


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
    None so that the other jobs go on; in a single run the error propagates. A job that then
    finishes in that folder (the sweep re-run, the job resumed) renames the earlier attempt's
    report to ``failed.earlier.json``, so that ``failed.json`` always means "the last attempt failed"."""

    def wrapped(cfg: DictConfig):
        try:
            result = fn(cfg)
            if HydraConfig.get().mode == RunMode.MULTIRUN:
                earlier = os.path.join(HydraConfig.get().runtime.output_dir, "failed.json")
                if os.path.isfile(earlier):
                    os.replace(earlier, os.path.join(os.path.dirname(earlier), "failed.earlier.json"))
            return result
        except Exception as err:  # noqa: BLE001
            if HydraConfig.get().mode != RunMode.MULTIRUN:
                raise
            out = HydraConfig.get().runtime.output_dir
            if isinstance(err, FinishedRunError | RunLockedError):  # another run's folder: write nothing into it
                print(f"[equipose] job {HydraConfig.get().job.num} not run: {err}")
                return None
            with open(os.path.join(out, "failed.json"), "w") as f:
                json.dump({"error": repr(err), "traceback": traceback.format_exc(), **run_info(cfg)}, f, indent=1)
            print(f"[equipose] job {HydraConfig.get().job.num} failed: {err!r} (details in {out}/failed.json)")
            return None

    wrapped.__doc__, wrapped.__name__ = fn.__doc__, fn.__name__
    return wrapped


def _resume_path(cfg: DictConfig, out: str, finished: bool) -> str | None:
    """The checkpoint to resume from: ``ckpt_path`` as given (``last`` = this folder's), or with
    ``resume=true`` this folder's ``checkpoints/last.ckpt`` when an earlier, unfinished attempt
    left one (a finished run re-run with ``skip_if_done=false`` starts afresh)."""
    last = os.path.join(out, "checkpoints", "last.ckpt")
    if cfg.ckpt_path == "last":
        if not os.path.isfile(last):
            raise FileNotFoundError(f"ckpt_path=last but {last} does not exist; resume inside the killed run's folder "
                                    f"(hydra.run.dir=<run dir>) or start without ckpt_path.")
        return last
    if cfg.ckpt_path is not None:
        return cfg.ckpt_path
    if cfg.resume and os.path.isfile(last) and not finished:
        print(f"[equipose] resuming from {last} (an earlier attempt of this run; resume=false starts afresh)")
        return last
    return None


def read_checkpoint(path: str) -> dict:
    """A checkpoint's contents, or a ``ValueError`` naming it and the other checkpoints beside it."""
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - truncated, corrupt or foreign files alike
        folder = os.path.dirname(os.path.abspath(path))
        others = sorted(f for f in os.listdir(folder) if f.endswith(".ckpt") and f != os.path.basename(path)) if os.path.isdir(folder) else []
        hint = (f" Other checkpoints there: {', '.join(others)} (resume from one with ckpt_path={os.path.join(folder, others[-1])})."
                if others else " There is no other checkpoint there.")
        raise ValueError(f"checkpoint {path} cannot be read ({type(err).__name__}: {str(err)[:200]}).{hint}") from err
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "hyper_parameters" not in ckpt:
        raise ValueError(f"{path} is not a Lightning checkpoint of equipose's PoseModule (no state_dict/hyper_parameters).")
    return ckpt


def _check_resume(path: str, module: PoseModule, optimizer_name: str) -> None:
    """Resuming continues the same training: the checkpoint's hyperparameters (model, loss,
    readout, data, classes) and optimizer must be this run's."""
    ckpt = read_checkpoint(path)
    theirs, ours = ckpt["hyper_parameters"], dict(module.hparams)
    keys = ("model", "loss", "class_names", "loglik_level", "data")
    diff = {k: (theirs.get(k), ours.get(k)) for k in keys if _plain_eq(theirs.get(k), ours.get(k)) is False}
    states = ckpt.get("optimizer_states") or []
    if states and "param_groups" in states[0]:
        group = states[0]["param_groups"][0]
        kind = "SGD" if "nesterov" in group else "AdamW" if "amsgrad" in group else None
        if kind and kind != optimizer_name:
            diff["optimizer"] = (kind, optimizer_name)
    if diff:
        listed = "; ".join(f"{k}: {a!r} in the checkpoint, {b!r} now" for k, (a, b) in diff.items())
        raise ValueError(f"cannot resume {path} into another configuration ({listed}). Resume with the settings it was "
                         f"trained with, or start afresh elsewhere (resume=false, hydra.run.dir=...).")


def _plain_eq(a, b) -> bool:
    norm = lambda x: json.loads(json.dumps(x, default=str))  # noqa: E731 - tuples and lists alike
    return norm(a) == norm(b)


@_guard
def train(cfg: DictConfig) -> dict | None:
    """Train, then test the best checkpoint.

    Returns
    -------
    dict
        ``{"val": ..., "test": ...}``: the last validation metrics and the test metrics (class
        means, ``global/*``, ``per_class/<name>/*``), as written to ``metrics.json``, which also
        records this process's ``timing`` (seconds): ``data_s`` (preparing the data, rendering a
        missing set included), ``fit_s`` (training and validation; of the resumed part only, for
        a resumed run), ``test_s``.
    """
    out = HydraConfig.get().runtime.output_dir
    metrics_path = os.path.join(out, "metrics.json")
    config = resolved_config(cfg)
    fingerprint = config_fingerprint(config)
    with RunLock(out):
        finished, done = _check_finished(cfg, metrics_path, fingerprint, config)
        if done is not None:
            return done
        _check_values(cfg)
        L.seed_everything(cfg.seed, workers=True)
        start = time.perf_counter()
        datamodule, module = build_training(cfg)
        timing = {"data_s": time.perf_counter() - start}
        resume = _resume_path(cfg, out, finished)
        if resume is not None:
            _check_resume(resume, module, get_class(cfg.optimizer._target_).__name__)
        _write_hydra_files(cfg, out)
        loggers = _loggers(cfg)
        skipped = _skipped(datamodule)
        for stage, counts in skipped.items():
            print(f"[equipose] {stage} split: skipped " + ", ".join(f"{n} ({reason})" for reason, n in counts.items()))
        info = {**run_info(cfg), "config_fingerprint": fingerprint, "config": config, "skipped": skipped}
        trainer = instantiate(cfg.trainer, logger=loggers or False, callbacks=_callbacks(cfg, loggers, info, out),
                              plugins=[AtomicCheckpointIO()])
        start = time.perf_counter()
        trainer.fit(module, datamodule, ckpt_path=resume, weights_only=True)
        timing["fit_s"] = time.perf_counter() - start
        best = getattr(trainer.checkpoint_callback, "best_model_path", None) if trainer.checkpoint_callback else None
        if best and any(isinstance(c, WeightAveraging) for c in trainer.callbacks):
            # lever=ema: the checkpoint's weights are the average, but WeightAveraging.on_load_checkpoint
            # puts the raw ones back (for resuming); test the average, as eval.py and predict load it
            module.load_state_dict(torch.load(best, map_location="cpu", weights_only=True)["state_dict"])
            best = None
        start = time.perf_counter()
        trainer.test(module, datamodule, ckpt_path=best or None, weights_only=True)
        timing["test_s"] = time.perf_counter() - start
        for callback in trainer.callbacks:
            if isinstance(callback, MetricsJson):
                callback.record(trainer, timing=timing)
    _print_summary(module.test_results, module.class_names, out)
    print(f"[equipose] time: data {timing['data_s']:.0f} s, training {timing['fit_s'] / 60:.1f} min, "
          f"test {timing['test_s']:.0f} s")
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


def load_module(path: str, ckpt: dict | None = None, **overrides) -> PoseModule:
    """A trained :class:`PoseModule` from a Lightning checkpoint, its weights loaded strictly.

    Parameters
    ----------
    path : str
    ckpt : dict, optional
        The checkpoint's contents when the caller has read them already (:func:`read_checkpoint`).
    **overrides
        Constructor arguments that replace the checkpoint's (``readout``, ``loglik_level``,
        ``class_names``, ``symmetric_classes``, ``data``), e.g. another readout for evaluation.
    """
    if ckpt is None:
        if not os.path.isfile(path):
            raise FileNotFoundError(f"checkpoint {path} does not exist.")
        ckpt = read_checkpoint(path)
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


def _checkpoint_inputs(hp: dict) -> tuple[int, dict]:
    """Image size and input settings (:data:`~equipose.platform.module.DATA_DEFAULTS` keys) a
    checkpoint's model was trained with, from its hyperparameters alone (no model is built)."""
    from equipose.nn import PosePredictor

    default_size = inspect.signature(PosePredictor).parameters["image_size"].default
    return (hp.get("model") or {}).get("image_size", default_size), {**DATA_DEFAULTS, **(hp.get("data") or {})}


def _input_overrides(cfg: DictConfig, image_size: int, data: dict) -> dict:
    """The checkpoint's image size, normalisation and channels for the evaluation DataModule,
    except where the command line sets them."""
    given = {o.split("=")[0].lstrip("+~") for o in HydraConfig.get().overrides.task}
    target = get_class(cfg.dataset.datamodule._target_)
    params = inspect.signature(target).parameters
    out = {"image_size": image_size}
    for key in ("normalize", "channels"):
        if key in params and f"dataset.datamodule.{key}" not in given and data.get(key) is not None:
            out[key] = data[key]
    return out


def _frames_line(module: PoseModule, cfg: DictConfig) -> str:
    trained = module.data.get("dataset") or "an unnamed dataset"
    frame_t = module.data.get("label_frame", "object_to_camera")
    frame_e = getattr(cfg.dataset.label_frame, "value", cfg.dataset.label_frame)
    return (f"[equipose] checkpoint trained on {trained} (files: {frame_t}), evaluated on {cfg.dataset.name} (files: "
            f"{frame_e}); both loaded as object-to-camera labels, network frame via equipose.nn.label_frame")


@_guard
def _rendered_record(cfg: DictConfig) -> dict | None:
    """The ``render.json`` of the dataset's folder when the dataset renders itself and the folder
    holds a finished render, else None."""
    node = cfg.dataset.datamodule
    if OmegaConf.select(node, "render") is None or not OmegaConf.select(node, "root"):
        return None
    from equipose.render.jobs import read_manifest

    record = read_manifest(str(node.root))
    return None if record is None else {k: v for k, v in record.items() if k != "test_symmetries"}


def evaluate(cfg: DictConfig) -> dict:
    """Test a checkpoint on the configured dataset (also across datasets).

    Writes ``metrics.json`` and ``predictions.csv`` into the run folder and returns the test
    metrics. The image size, normalisation and channels are the checkpoint's unless the command
    line sets them; the readout and the log-likelihood level are this run's. A rendered set
    already on disk is evaluated as rendered (its ``render.json``, recorded in metrics.json),
    whatever ``dataset.datamodule.render`` says; a missing one is rendered with those settings.
    """
    if not os.path.isfile(cfg.ckpt_path):
        raise FileNotFoundError(f"checkpoint {cfg.ckpt_path} does not exist.")
    ckpt = read_checkpoint(cfg.ckpt_path)
    image_size, data = _checkpoint_inputs(ckpt["hyper_parameters"])
    if cfg.image_size is None:
        with open_dict(cfg):
            cfg.image_size = image_size  # every ${image_size} (dataset folder, render settings) follows
    overrides, rendered = _input_overrides(cfg, image_size, data), _rendered_record(cfg)
    if rendered is not None:  # a rendered set on disk is evaluated as it is (its settings need not be repeated)
        overrides["render"] = None
        print(f"[equipose] evaluating {cfg.dataset.datamodule.root} as rendered there: "
              f"{ {k: rendered[k] for k in ('test_models_per_class', 'test_views', 'image_size') if k in rendered} }")
    datamodule = instantiate(cfg.dataset.datamodule, **overrides)
    datamodule.prepare_data()
    datamodule.setup("test")
    if datamodule.test_set is not None and len(datamodule.test_set) == 0:
        raise ValueError(f"the test split of dataset {cfg.dataset.name} is empty; nothing to evaluate.")
    names = tuple(cfg.dataset.class_names) if cfg.dataset.class_names != "auto" else ckpt["hyper_parameters"]["class_names"]
    readout = OmegaConf.to_container(cfg.readout, resolve=True, enum_to_str=True)
    module = load_module(cfg.ckpt_path, ckpt, readout=readout, loglik_level=cfg.dataset.get("loglik_level"), class_names=names,
                         symmetric_classes=getattr(datamodule, "symmetric_classes", None))
    print(_frames_line(module, cfg))
    out = HydraConfig.get().runtime.output_dir
    info = {**run_info(cfg), "ckpt_path": os.path.abspath(cfg.ckpt_path), "readout": module.readout.config(),
            "config": resolved_config(cfg), **({"rendered_set": rendered} if rendered is not None else {})}
    with RunLock(out):
        _write_hydra_files(cfg, out)
        trainer = instantiate(cfg.trainer, logger=_loggers(cfg) or False, callbacks=_output_callbacks(info, out))
        trainer.test(module, datamodule)
    _print_summary(module.test_results, module.class_names, out)
    return module.test_results
