"""What ``train.py`` does with a composed configuration: train, then test the best checkpoint."""

from __future__ import annotations

import os
import random
import time
import warnings

import lightning as L
import numpy as np
import torch
from hydra.core.hydra_config import HydraConfig
from hydra.utils import get_class, instantiate
from lightning.pytorch.callbacks import ModelCheckpoint, WeightAveraging
from omegaconf import DictConfig, OmegaConf

from .callbacks import MetricsJson
from .folders import check_data_dir, check_data_root
from .checkpoints import LAST, AtomicCheckpointIO, check_resume
from .guard import guard_job
from .ledger import RunFolder, decide_training
from .outputs import write_hydra_files
from .provenance import data_fingerprint, environment, run_info
from .resume import ExactResume
from .run_parts import data_kind, data_roots, finish_loggers, loggers, output_callbacks
from .schema import check_values
from .shared_runs import copy_finished_run
from .threads import apply_threads
from .summary import print_summary

__all__ = ["train", "build_training", "skipped_items"]


def _check_splits(cfg: DictConfig, datamodule, stages=("train", "test")) -> None:
    """Every split a run needs holds items, before any training."""
    datamodule.setup("fit")
    for stage in stages:
        split = getattr(datamodule, f"{stage}_set", None)
        if split is not None and len(split) == 0:
            root = getattr(datamodule, "root", "?")
            raise ValueError(f"the {stage} split of dataset {cfg.dataset.name} (root {root}) is empty; check the folder "
                             f"(dataset.datamodule.root=...) and its selection options (classes, views_per_model, shapes).")


def skipped_items(datamodule) -> dict:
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


def _check_module(cfg: DictConfig) -> None:
    """Build the ``PoseModule`` of ``cfg`` once before any data is prepared, and drop it: a
    model, loss or readout value its constructors refuse (``loss.weights=foo``, a weights list
    of the wrong length, ``readout.level=-1``) is then refused in a second, not after minutes of
    rendering. The class names are the configuration's, or placeholders where they come from
    the data (``class_names: auto``); building the module costs about a second. The random
    states (torch, numpy, Python) are restored afterwards, so that the module trained draws the
    same initial weights as without the check."""
    names = cfg.dataset.class_names
    names = ("class",) if names == "auto" else tuple(names)
    python_state, numpy_state = random.getstate(), np.random.get_state()
    try:
        with torch.random.fork_rng(devices=[]):
            instantiate(cfg.module, class_names=names, _convert_="all")
    finally:
        random.setstate(python_state)
        np.random.set_state(numpy_state)


def build_training(cfg: DictConfig) -> tuple:
    """The DataModule (its data prepared — a missing rendered set is rendered, and its record
    names the symmetric classes — and its splits checked) and the ``PoseModule`` of a training
    configuration, as ``train.py`` builds them. The module's values are checked before the data
    are prepared (:func:`_check_module`)."""
    check_data_dir(OmegaConf.select(cfg, "paths.data_dir"))
    datamodule = instantiate(cfg.dataset.datamodule)
    check_data_root(getattr(datamodule, "root", None))
    _check_module(cfg)
    datamodule.prepare_data()
    _check_splits(cfg, datamodule)
    data = {**OmegaConf.to_container(cfg.module.data, resolve=True, enum_to_str=True),
            "image_mode": getattr(datamodule, "image_mode", "RGB")}
    module = instantiate(cfg.module, class_names=_class_names(cfg, datamodule), data=data, _convert_="all",
                         symmetric_classes=getattr(datamodule, "symmetric_classes", None))
    return datamodule, module


def _callbacks(cfg: DictConfig, with_loggers: bool, info: dict, out: str) -> list:
    result = []
    for name, c in (cfg.get("callbacks") or {}).items():
        if c is None or (name == "lr_monitor" and not with_loggers):
            continue  # switched off (callbacks.<name>=null), or Lightning's LearningRateMonitor without a logger
        result.append(instantiate(c))
    return [*result, ExactResume(), *output_callbacks(info, out)]


def _last_checkpoint(trainer: L.Trainer) -> ModelCheckpoint | None:
    """The callback that writes ``checkpoints/last.ckpt``: conf/callbacks' ``last_checkpoint``
    (``monitor=None``, ``filename=last``: every validation), or a ``save_last`` one."""
    checkpoints = [c for c in trainer.callbacks if isinstance(c, ModelCheckpoint)]
    return next((c for c in checkpoints if c.monitor is None and c.filename == "last"),
                next((c for c in checkpoints if c.save_last), None))


def _best_checkpoint(trainer: L.Trainer) -> str | None:
    """The best checkpoint's path: that of the first ModelCheckpoint that monitors a metric."""
    monitored = next((c for c in trainer.callbacks if isinstance(c, ModelCheckpoint) and c.monitor is not None), None)
    return (monitored.best_model_path or None) if monitored is not None else None


def _set_aside_checkpoints(out: str) -> str | None:
    """A run that starts afresh in a folder holding another run's checkpoints (``skip_if_done=false``
    or ``resume=false`` over a finished run) moves them to ``checkpoints.replaced-<UTC time>/``, so
    that no old best checkpoint stays under a name the new run would be read by; returns where."""
    folder = os.path.join(out, "checkpoints")
    if not os.path.isdir(folder) or not any(f.endswith(".ckpt") for f in os.listdir(folder)):
        return None
    aside = os.path.join(out, f"checkpoints.replaced-{time.strftime('%Y%m%dT%H%M%S', time.gmtime())}")
    os.replace(folder, aside)
    print(f"[equipose] this run starts afresh: the checkpoints of the run it replaces are kept in {aside}")
    return aside


def _one_file_for_last_and_best(trainer: L.Trainer, out: str) -> None:
    """Where the best checkpoint is of the run's last step, ``last.ckpt`` becomes a hard link to it:
    one file on disk for the two names (a resumed run replaces the link by a new file)."""
    best, checkpoint = _best_checkpoint(trainer), _last_checkpoint(trainer)
    if not best or checkpoint is None or trainer.global_rank != 0:
        return
    last = os.path.join(out, LAST) if checkpoint.dirpath is None else os.path.join(checkpoint.dirpath, "last.ckpt")
    if not (os.path.isfile(best) and os.path.isfile(last)) or os.path.samefile(best, last):
        return
    steps = [torch.load(p, map_location="cpu", weights_only=True, mmap=True).get("global_step") for p in (best, last)]
    if steps[0] is None or steps[0] != steps[1]:
        return
    tmp = last + ".link"
    os.link(best, tmp)
    os.replace(tmp, last)


def _save_last(trainer: L.Trainer, out: str) -> None:
    """``checkpoints/last.ckpt`` holds the end of fit: it is written at validation ends, and a run
    stopped by ``max_steps`` between two of them would otherwise leave an earlier step there
    (rank zero writes; every rank takes part, as Lightning's saving requires). Without a
    ``last_checkpoint`` callback (``debug=fdr``) none is written."""
    checkpoint = _last_checkpoint(trainer)
    if checkpoint is None or trainer.interrupted:
        return
    last = os.path.join(out, LAST) if checkpoint.dirpath is None else os.path.join(checkpoint.dirpath, "last.ckpt")
    if getattr(checkpoint, "_last_global_step_saved", None) == trainer.global_step and os.path.isfile(last):
        return
    trainer.save_checkpoint(last)
    checkpoint.last_model_path = last


@guard_job
def train(cfg: DictConfig) -> dict | None:
    """Train, then test the best checkpoint.

    Returns
    -------
    dict
        ``{"val": ..., "test": ...}``: the last validation metrics and the test metrics (class
        means, ``global/*``, ``per_class/<name>/*``), as written to ``metrics.json``, which also
        records this process's ``timing`` (seconds): ``data_s`` (preparing the data, rendering a
        missing set included), ``fit_s`` (training and validation; of the resumed part only, for
        a resumed run), ``test_s``; the ``environment`` and the ``data_fingerprint``
        (:mod:`equipose.platform.provenance`); and, for a run that was restarted, ``resumed``:
        one ``{"global_step", "epoch", "git_commit"}`` per restart, where it resumed. With
        ``reuse_runs=true``, a finished run of the same settings elsewhere under
        ``paths.log_dir`` is copied here instead (:mod:`equipose.platform.shared_runs`; its
        record gains ``shared_from``); with ``reuse_records=true`` also a published record
        under ``paths.records_dir`` (its metrics only).
    """
    out = HydraConfig.get().runtime.output_dir
    folder = RunFolder(out)
    with folder.lock():
        decision = decide_training(cfg, folder, check=lambda: check_values(cfg))
        settings = decision.settings
        if decision.action == "skip":
            return decision.results
        if decision.action == "reuse":
            write_hydra_files(cfg, out)
            info = run_info(cfg)
            return copy_finished_run(decision.source, out, cfg.paths.log_dir,
                                     {"overrides": info["overrides"], "output_dir": info["output_dir"]}, decision.records_dir)
        apply_threads(cfg)
        L.seed_everything(cfg.seed, workers=True)
        start = time.perf_counter()
        datamodule, module = build_training(cfg)
        timing = {"data_s": time.perf_counter() - start}
        resume = decision.checkpoint
        point = None
        if resume is None:
            _set_aside_checkpoints(out)
        if resume is not None:
            point = check_resume(resume, module, get_class(cfg.optimizer._target_).__name__)
        write_hydra_files(cfg, out)
        kind = data_kind(cfg, datamodule)
        skipped = skipped_items(datamodule)
        for stage, counts in skipped.items():
            print(f"[equipose] {stage} split: skipped " + ", ".join(f"{n} ({reason})" for reason, n in counts.items()))
        info = {**run_info(cfg), "config_fingerprint": settings.fingerprint, "config": settings.config, "skipped": skipped,
                "environment": environment(), "data_fingerprint": data_fingerprint(*data_roots(datamodule)), "data": kind}
        if kind["stand_in"]:
            print(f"[equipose] data: {kind['label']} — a rendered stand-in, not the release")
        active = loggers(cfg, "train", info)
        if point is not None:  # every restart of this run: where it resumed, with which code
            info["resumed"] = [*decision.resumed, {**point, "git_commit": info.get("git_commit")}]
        try:
            module = _fit_and_test(cfg, module, datamodule, resume, info, out, active, timing)
        finally:
            finish_loggers(active)
    print_summary(module.test_results, module.class_names, out)
    print(f"[equipose] time: data {timing['data_s']:.0f} s, training {timing['fit_s'] / 60:.1f} min, "
          f"test {timing['test_s']:.0f} s")
    return {"val": module.val_results, "test": module.test_results}


def _fit_and_test(cfg: DictConfig, module, datamodule, resume, info: dict, out: str, active: list, timing: dict):
    """Fit (from ``resume`` where given), write ``last.ckpt``, test the best checkpoint and write
    the record; returns the module."""
    trainer = instantiate(cfg.trainer, logger=active or False, callbacks=_callbacks(cfg, bool(active), info, out),
                          plugins=[AtomicCheckpointIO()])
    start = time.perf_counter()
    with warnings.catch_warnings():
        # the DataModule restores the sampler's position itself (its state_dict), which
        # Lightning's check for a resumable DataLoader does not see
        warnings.filterwarnings("ignore", message="You're resuming from a checkpoint that ended before the epoch ended")
        trainer.fit(module, datamodule, ckpt_path=resume, weights_only=True)
    timing["fit_s"] = time.perf_counter() - start
    _save_last(trainer, out)
    _one_file_for_last_and_best(trainer, out)
    best = _best_checkpoint(trainer)
    if best and any(isinstance(c, WeightAveraging) for c in trainer.callbacks):
        # lever=ema: the checkpoint's weights are the average, but WeightAveraging.on_load_checkpoint
        # puts the raw ones back (for resuming); test the average, as eval.py and predict load it
        module.load_state_dict(torch.load(best, map_location="cpu", weights_only=True)["state_dict"])
        best = None
    start = time.perf_counter()
    trainer.test(module, datamodule, ckpt_path=best or None, weights_only=True)
    timing["test_s"] = time.perf_counter() - start
    # on a GPU, the peak memory the run allocated there (training, validation and test)
    cuda = {"cuda_peak_memory_mib": torch.cuda.max_memory_allocated() / 2**20} if module.device.type == "cuda" else {}
    for callback in trainer.callbacks:
        if isinstance(callback, MetricsJson):
            callback.record(trainer, timing=timing, **cuda)
    return module
