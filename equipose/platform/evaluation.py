"""What ``eval.py`` does with a composed configuration: test a checkpoint on a dataset."""

from __future__ import annotations

import copy
import inspect
import os

from hydra.core.hydra_config import HydraConfig
from hydra.utils import get_class, instantiate
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import ValidationError

from .checkpoints import check_class_names, checkpoint_inputs, load_module, read_checkpoint
from .folders import check_data_dir, check_data_root
from .guard import guard_job
from .module import PoseModule
from .ledger import METRICS, RunFolder, Settings, listed_differences
from .outputs import FolderConflictError, check_writable, read_record, write_hydra_files
from .provenance import data_fingerprint, environment, run_info
from .summary import print_summary
from .threads import apply_threads
from .run_parts import data_kind, data_roots, finish_loggers, loggers, output_callbacks

__all__ = ["evaluate"]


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
            f"{frame_e}); both loaded as object-to-camera labels, network frame via equipose.data.label_frame")


def _rendered_record(cfg: DictConfig) -> dict | None:
    """The ``render.json`` of the dataset's folder when the dataset renders itself and the folder
    holds a finished render, else None."""
    node = cfg.dataset.datamodule
    if OmegaConf.select(node, "render") is None or not OmegaConf.select(node, "root"):
        return None
    from equipose.render.jobs import read_manifest

    record = read_manifest(str(node.root))
    return None if record is None else {k: v for k, v in record.items() if k != "test_symmetries"}


def _training_record(cfg: DictConfig) -> tuple[str, dict]:
    """(path, contents) of the training run's ``metrics.json`` beside the checkpoint's
    ``checkpoints/`` folder (``{}`` where there is none)."""
    path = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(cfg.ckpt_path))), METRICS)
    return path, read_record(path)


def _trained_dataset(cfg: DictConfig, training: tuple[str, dict] | None = None) -> tuple[DictConfig, str] | None:
    """The dataset block of the training run the checkpoint comes from (its ``metrics.json``
    beside ``checkpoints/``), with this command line's ``dataset.*`` overrides on top — or None
    where there is no such record, or the command chose another dataset (``dataset=``).

    A checkpoint is evaluated on the data it was trained on unless told otherwise, whatever the
    dataset (ModelNet10, PASCAL3D+ or its stand-in, SYMSOL, meshes): of the same dataset as
    eval.yaml's default the recorded block is merged into it; of another, it replaces it whole
    (its DataModule and its settings). The recorded root moves with the data folder
    (``<data_dir>`` of the record → this run's ``paths.data_dir``); the loader workers and batch
    size stay this command's. Returns the block and the record's path.

    Raises
    ------
    ValueError
        The record's dataset block does not fit this version's dataset settings (a record of
        older code): naming the record and the way to choose the data outright."""
    record, contents = training or _training_record(cfg)
    config = contents.get("config")
    config = config if isinstance(config, dict) else {}
    trained = config.get("dataset") if config.get("task") == "train" else None
    if not isinstance(trained, dict):
        return None
    given = [o.split("=", 1)[0].lstrip("+~") for o in HydraConfig.get().overrides.task]
    if "dataset" in given:
        return None  # a dataset chosen on the command line is evaluated as chosen
    trained = copy.deepcopy(trained)
    node = trained.get("datamodule") or {}
    # a record writes the run's folders as <data_dir>, <root_dir>, ... (provenance.resolved_config)
    folders = {f"<{k}>": str(cfg.paths[k]) for k in ("data_dir", "root_dir", "log_dir") if cfg.paths.get(k)}
    folders["<output_dir>"] = os.path.dirname(record)
    for key, value in node.items():  # the root, and every other folder it names (PASCAL3D+'s synthetic images)
        for placeholder, folder in folders.items():
            if isinstance(value, str) and (value == placeholder or value.startswith(placeholder + "/")):
                node[key] = folder + value[len(placeholder):]
    for key in ("num_workers", "batch_size"):  # how fast this machine reads, not which data
        node.pop(key, None)
    try:
        if trained.get("name") == cfg.dataset.name:
            block = OmegaConf.merge(cfg.dataset, trained)
        else:  # another dataset: its block whole, on the schema of eval.yaml's
            block = copy.deepcopy(cfg.dataset)
            with open_dict(block):
                for key in [k for k in block if k not in trained and k != "datamodule"]:
                    del block[key]
                block.datamodule = trained.get("datamodule") or {}
                for key, value in trained.items():
                    if key != "datamodule":
                        block[key] = value
    except (ValidationError, KeyError) as err:
        raise ValueError(f"the dataset settings of {record} do not fit this version's ({type(err).__name__}: "
                         f"{str(err).splitlines()[0]}); choose the data outright: dataset=<name> with "
                         f"dataset.datamodule.root=<folder>.") from None
    for key in given:
        if key.startswith("dataset."):
            OmegaConf.update(block, key[len("dataset."):], OmegaConf.select(cfg, key), force_add=True)
    return block, record


def _seed_of_checkpoint(cfg: DictConfig, record: dict) -> None:
    """An evaluation's ``seed`` is that of the training run its checkpoint comes from (``record``,
    its metrics.json), unless the command line sets it: the seed names which trained run a
    reading is of, so that the readings of one checkpoint pair up across an evaluation sweep's
    settings (the verdict rule's paired test)."""
    given = {o.split("=", 1)[0].lstrip("+~") for o in HydraConfig.get().overrides.task}
    if "seed" in given:
        return
    seed = record.get("seed")
    if isinstance(seed, int):
        with open_dict(cfg):
            cfg.seed = seed


def _check_checkpoint_path(path: str) -> None:
    if path == "last":
        raise FileNotFoundError("ckpt_path=last names a training run's own folder (train.py resumes it); eval.py needs the "
                                "checkpoint file: ckpt_path=<run folder>/checkpoints/last.ckpt (or another .ckpt there).")
    if not os.path.isfile(path):
        raise FileNotFoundError(f"checkpoint {path} does not exist; give ckpt_path=<run folder>/checkpoints/<name>.ckpt.")


def _check_folder(out: str, settings: Settings) -> None:
    """An evaluation writes ``metrics.json`` and ``predictions.csv`` into its folder: a folder
    holding another run's results (a training run, or an evaluation of other settings) is
    refused instead of being overwritten; the same evaluation again replaces its own."""
    folder = RunFolder(out)
    if not folder.has_record:
        return
    done = folder.record
    if not isinstance(done.get("config"), dict):
        raise FolderConflictError(f"{out} holds a metrics.json that is not an evaluation record; nothing was changed there. "
                                  f"Evaluate into another folder (hydra.run.dir=...).")
    task = done["config"].get("task")
    if task != settings.config.get("task"):
        raise FolderConflictError(f"{out} holds the results of a {task} run (metrics.json, predictions.csv); nothing was "
                                  f"changed there. Evaluate into another folder (hydra.run.dir=...).")
    diff = settings.differences(done)
    if diff:
        raise FolderConflictError(f"{out} holds the results of another run ({listed_differences(diff, 8)}); nothing was "
                                  f"changed there. Evaluate into another folder (hydra.run.dir=...).")


@guard_job
def evaluate(cfg: DictConfig) -> dict | None:
    """Test a checkpoint on the configured dataset (also across datasets).

    Writes ``metrics.json`` and ``predictions.csv`` into the run folder and returns the test
    metrics. The data are those the checkpoint was trained on where its training run's record
    lies beside it (:func:`_trained_dataset`; ``dataset=`` chooses others, ``dataset.*`` overrides
    apply on top); the image size, normalisation and channels are the checkpoint's unless the
    command line sets them; the readout and the log-likelihood level are this run's. A rendered set
    already on disk is evaluated as rendered (its ``render.json``, recorded in metrics.json),
    whatever ``dataset.datamodule.render`` says; a missing one is rendered with those settings.
    A model with a class embedding is evaluated only on its own class list. In a multirun a
    failing job writes ``failed.json`` and the others go on (:func:`~equipose.platform.guard.guard_job`).
    """
    if OmegaConf.is_missing(cfg, "ckpt_path"):
        raise FileNotFoundError("eval.py needs a checkpoint: python eval.py ckpt_path=<run folder>/checkpoints/last.ckpt.")
    _check_checkpoint_path(cfg.ckpt_path)
    apply_threads(cfg)
    out = HydraConfig.get().runtime.output_dir
    check_writable(out)
    ckpt = read_checkpoint(cfg.ckpt_path)
    hp = ckpt["hyper_parameters"]
    image_size, data = checkpoint_inputs(hp)
    if cfg.image_size is not None and int(cfg.image_size) != int(image_size):
        raise ValueError(f"image_size={cfg.image_size} does not match the checkpoint's {image_size} ({cfg.ckpt_path}): "
                         f"leave image_size out (the checkpoint's is used).")
    if cfg.image_size is None:
        with open_dict(cfg):
            cfg.image_size = image_size  # every ${image_size} (dataset folder, render settings) follows
    training = _training_record(cfg)  # read once: the seed and the data it was trained on
    _seed_of_checkpoint(cfg, training[1])
    trained = _trained_dataset(cfg, training)
    if trained is not None:
        block, record = trained
        with open_dict(cfg):
            cfg.dataset = block
        print(f"[equipose] evaluating on the data the checkpoint was trained on ({record}): "
              f"{cfg.dataset.datamodule.get('root')} (dataset=... or dataset.datamodule.root=... to choose other data)")
    settings = Settings.of(cfg)
    _check_folder(out, settings)  # every check before anything is written: a refused evaluation writes nothing
    check_data_dir(OmegaConf.select(cfg, "paths.data_dir"))
    check_data_root(OmegaConf.select(cfg, "dataset.datamodule.root"))
    if cfg.dataset.class_names != "auto":
        names = tuple(cfg.dataset.class_names)
        check_class_names(cfg.ckpt_path, hp, names, cfg.dataset.name)
    overrides, rendered = _input_overrides(cfg, image_size, data), _rendered_record(cfg)
    if rendered is not None:  # a rendered set on disk is evaluated as it is (its settings need not be repeated)
        overrides["render"] = None
        if "stand_in" in inspect.signature(get_class(cfg.dataset.datamodule._target_)).parameters:
            overrides["stand_in"] = False  # the PASCAL3D+ stand-in there: read, never rendered or re-checked
        print(f"[equipose] evaluating {cfg.dataset.datamodule.root} as rendered there: "
              f"{ {k: rendered[k] for k in ('test_models_per_class', 'test_views', 'image_size') if k in rendered} }")
    datamodule = instantiate(cfg.dataset.datamodule, **overrides)
    datamodule.prepare_data()
    datamodule.setup("test")
    if datamodule.test_set is not None and len(datamodule.test_set) == 0:
        raise ValueError(f"the test split of dataset {cfg.dataset.name} is empty; nothing to evaluate.")
    if cfg.dataset.class_names == "auto":  # the data's own list (listed classes were checked before any data)
        names = tuple(getattr(datamodule, "class_names", None) or hp["class_names"])
        check_class_names(cfg.ckpt_path, hp, names, cfg.dataset.name)
    readout = OmegaConf.to_container(cfg.readout, resolve=True, enum_to_str=True)
    module = load_module(cfg.ckpt_path, ckpt, readout=readout, loglik_level=cfg.dataset.get("loglik_level"), class_names=names,
                         symmetric_classes=getattr(datamodule, "symmetric_classes", None))
    print(_frames_line(module, cfg))
    kind = data_kind(cfg, datamodule)
    if kind["stand_in"]:
        print(f"[equipose] data: {kind['label']} — a rendered stand-in, not the release")
    info = {**run_info(cfg), "ckpt_path": os.path.abspath(cfg.ckpt_path), "readout": module.readout.config(),
            "config": settings.config, "environment": environment(), "data_fingerprint": data_fingerprint(*data_roots(datamodule)),
            "data": kind, **({"rendered_set": rendered} if rendered is not None else {})}
    with RunFolder(out).lock():
        _check_folder(out, settings)  # again under the lock: another job may have written there since
        write_hydra_files(cfg, out)
        active = loggers(cfg, "eval", info)
        try:
            trainer = instantiate(cfg.trainer, logger=active or False, callbacks=output_callbacks(info, out))
            trainer.test(module, datamodule)
        finally:
            finish_loggers(active)
    print_summary(module.test_results, module.class_names, out)
    return module.test_results
