"""Structured configs (dataclasses) that type-check the composed Hydra configuration.

``register_configs()`` stores them in Hydra's ConfigStore — ``train_schema`` and ``eval_schema``
(the roots of ``conf/train.yaml`` and ``conf/eval.yaml``, which type ``dataset``, ``loss`` and
``readout``) and ``model/schema`` (the base of ``conf/model/default.yaml``) — and registers the
resolver ``equipose.sweep_id`` of the sweep folders. A wrong type (``lmax=abc``), an unknown key
(``model.lmx=3``, ``dataset.invert_label=true``) or an unknown choice
(``dataset.label_frame=up``, ``readout.method=argmax``) fails at composition with Hydra's
message naming the key. :func:`check_values` checks what types cannot — ranges, numbers in the
untyped optimizer and scheduler groups, keys added with ``+`` — before any data is touched.
:class:`ModelSchema` is derived from the predictors' signatures
(:func:`equipose.nn.predictor_defaults`); ``tests/platform/test_schema.py`` holds :class:`LossSchema` against
:func:`equipose.nn.losses.build_loss` and :class:`ReadoutSchema` against
:class:`equipose.so3.Readout`, so that the defaults live in one place each.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field, make_dataclass
from enum import Enum
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from equipose.data.label_frame import LabelFrame
from equipose.platform.outputs import HOW_A_JOB_RUNS

__all__ = ["register_configs", "sweep_id", "check_values", "cuda_accelerator", "TrainSchema", "EvalSchema", "ModelSchema",
           "ReadoutSchema", "DatasetSchema", "LossSchema", "LabelFrame", "ReadoutMethod", "GridKind", "LossName",
           "SymmetricTarget"]


class _Choice(str, Enum):
    """A config choice; interpolates as its value (``name: symsol1_${loss.name}`` → ``symsol1_mse``)."""

    def __str__(self) -> str:
        return self.value


class ReadoutMethod(_Choice):
    flat = "flat"
    hierarchical = "hierarchical"
    refine = "refine"


class GridKind(_Choice):
    healpix = "healpix"
    random = "random"
    fibonacci = "fibonacci"


class LossName(_Choice):
    mse = "mse"
    l1 = "l1"
    huber = "huber"
    cosine = "cosine"
    geodesic = "geodesic"
    dist = "dist"
    joint = "joint"
    nll = "nll"  # the density heads (method=ipdf|fisher|laplace)


class LossReduction(_Choice):
    batch_mean = "batch_mean"  # eq. 1 summed over the coefficients, averaged over the batch
    mean = "mean"              # over batch × coefficients: PyTorch's MSELoss()
    sum = "sum"                # over batch and coefficients


class SymmetricTarget(_Choice):
    sample = "sample"  # one equivalent rotation drawn per sample and step (the paper, image2sphere)
    set = "set"        # the whole set: min over it (regression), −log Σ p (dist), mean (nll)


@dataclass
class ReadoutSchema:
    """:class:`equipose.so3.Readout` — ``readout/default`` (hierarchical to level 5) or
    ``readout=paper`` (flat argmax over the level-5 HEALPix grid)."""

    method: ReadoutMethod = ReadoutMethod.hierarchical
    level: int = 5
    grid: GridKind = GridKind.healpix
    grid_size: Optional[int] = None
    grid_seed: int = 0
    top_k: int = 8
    refine_steps: int = 10
    cache_wigner: bool = False
    cache_dtype: str = "float32"  # float16 halves the flat readout's cached grid matrix (trainer=gpu)
    chunk_size: int = 65536


@dataclass
class LossSchema:
    """:func:`equipose.nn.losses.build_loss` (``name`` and its keyword arguments)."""

    name: LossName = LossName.mse
    weights: Any = "uniform"  # uniform (the readout's) | paper | wigner_d | mean | per_degree | degree1_heavy | [w_0, ..., w_L] (equipose/nn/losses.py)
    weights_from: Any = None  # a schedule: start from these weights (a preset or a list), reach `weights` after weights_ramp
    weights_ramp: float = 0.5  # the fraction of training the schedule takes (loss.weights_from set)
    symmetric: SymmetricTarget = SymmetricTarget.sample
    reduction: LossReduction = LossReduction.batch_mean  # the scalar of eq. 1 the optimizer steps on (docs/fidelity.md)
    delta: float = 1.0
    level: int = 3
    subset: Optional[int] = None
    dist_weight: float = 1.0
    samples: int = 4096  # loss=nll with head=ipdf: random rotations per image and step


@dataclass
class DatasetSchema:
    """One dataset: its DataModule (``_target_``) and what the platform needs to know of it."""

    name: str = MISSING
    class_names: Any = MISSING  # a list, or "auto" (from the data)
    label_frame: LabelFrame = LabelFrame.object_to_camera  # what the files store (equipose.data.label_frame)
    loglik_level: Optional[int] = None
    datamodule: Any = MISSING


def _model_schema() -> type:
    """:class:`ModelSchema`, derived from the predictors' signatures
    (:func:`equipose.nn.predictor_defaults`): the model's defaults are defined there alone;
    the dict options default to ``{}``."""
    from equipose.nn import predictor_defaults

    fields = [(name, kind, field(default_factory=dict) if kind is dict else field(default=default))
              for name, (kind, default) in predictor_defaults().items()]
    schema = make_dataclass("ModelSchema", fields)
    schema.__module__ = __name__
    return schema


ModelSchema = _model_schema()


@dataclass
class _Common:
    task: str = MISSING
    name: str = MISSING
    seed: int = 0
    threads: Optional[int] = None  # torch threads of the job: equipose.platform.threads
    image_size: Optional[int] = 224
    batch_size: int = 64
    readout: ReadoutSchema = field(default_factory=ReadoutSchema)
    dataset: DatasetSchema = field(default_factory=DatasetSchema)
    paths: Any = MISSING
    trainer: Any = MISSING
    logger: Any = None
    callbacks: Any = None
    sweep_tag: str = ""  # appended to the sweep folder, e.g. sweep_tag='_${now:%Y-%m-%d_%H-%M-%S}'


@dataclass
class TrainSchema(_Common):
    lmax: int = 6
    method: Optional[str] = None  # set by the method group (conf/method): ours | i2s | ipdf | fisher | laplace
    ckpt_path: Optional[str] = None
    resume: bool = True  # an unfinished run with checkpoints/last.ckpt continues from it
    skip_if_done: bool = True
    reuse_runs: bool = False
    reuse_records: bool = False  # also the published records under paths.records_dir (equipose.platform.shared_runs)
    model: Any = MISSING
    loss: LossSchema = field(default_factory=LossSchema)
    optimizer: Any = MISSING
    scheduler: Any = None
    module: Any = MISSING


@dataclass
class EvalSchema(_Common):
    ckpt_path: str = MISSING


_NOT_IN_ID = (*HOW_A_JOB_RUNS, "ckpt_path", "experiment", "sweep")  # experiment and sweep: the name's first part


_SWEEP_ENV = "EQUIPOSE_SWEEP_ID"


def sweep_id(experiment, sweep, overrides, task: str = "train") -> str:
    """The folder name of a multirun: ``<experiment>-<sweep>`` and, when other overrides were
    given on the command line, 8 hex digits of their hash (sorted, so their order does not
    matter; paths, ``hydra.*``, ``sweep_tag``, ``skip_if_done``, ``reuse_runs``, ``reuse_records``, ``resume`` and — for training,
    where ``ckpt_path=last`` means "resume" — ``ckpt_path`` excluded; an evaluation sweep's
    checkpoint is part of its name). The same command gives the same folder — the basis of skip
    and resume.

    Hydra resolves ``hydra.sweep.dir`` first for the whole sweep (its overrides hold the swept
    lists, ``model/head=wigner,euler``) and then again in every job (its own values only). The
    sweep's name is therefore kept in the environment variable ``EQUIPOSE_SWEEP_ID`` at the
    first resolution in a process, and the jobs — in this process or in launchers' workers,
    which inherit the environment — use it.
    """
    if os.environ.get(_SWEEP_ENV):
        return os.environ[_SWEEP_ENV]
    skip = _NOT_IN_ID if str(task) != "eval" else tuple(k for k in _NOT_IN_ID if k != "ckpt_path")  # eval: the checkpoint counts
    rest = sorted(str(o) for o in (overrides or ()) if not str(o).lstrip("+~").startswith(skip))
    name = f"{experiment or 'default'}-{sweep or 'cli'}"
    if rest:
        name += "-" + hashlib.sha256("\n".join(rest).encode()).hexdigest()[:8]
    name = name.replace("/", "_")
    os.environ[_SWEEP_ENV] = name
    return name


def on_gpu(accelerator) -> bool:
    """``${equipose.on_gpu:${trainer.accelerator}}``: True for the GPU accelerators (gpu, cuda)."""
    return str(accelerator) in ("gpu", "cuda")


def cpus(cap: int = 4) -> int:
    """``${equipose.cpus:4}``: DataLoader workers for this machine — its usable cores (CPU
    affinity) less one for the training process, at most ``cap``, at least 0."""
    from .threads import usable_cores

    return max(0, min(int(cap), usable_cores() - 1))


# optimizer and scheduler keys that are not numbers (switches and names)
_NOT_NUMERIC = ("nesterov", "amsgrad", "foreach", "maximize", "fused", "capturable", "differentiable", "decoupled_weight_decay",
                "anneal_strategy", "cycle_momentum", "three_phase")


def check_values(cfg) -> None:
    """Values of a composed training configuration that its types cannot check, checked before
    any data is touched or rendered: no unknown key in the typed groups (Hydra's ``+key=value``
    adds keys even to them), ``seed`` in [0, 2³²), ``image_size`` an integer ≥ 16, ``model.lmax`` ≥ 1, and every
    optimizer and scheduler setting a number (``optimizer.lr=abc`` fails here instead of inside
    ``fit``), ``lr``, ``weight_decay``, ``momentum``, ``eps`` ≥ 0.

    Raises
    ------
    ValueError
        One line naming the key and what it takes.
    """
    import dataclasses

    top = {f.name for f in dataclasses.fields(TrainSchema if cfg.get("task") == "train" else EvalSchema)}
    unused = sorted(set(cfg.keys()) - top - {"hydra"})
    if unused:
        raise ValueError(f"unknown top-level key(s) {unused} (added with '+'?): nothing reads them; remove them, or "
                         f"set a key the configuration has (python train.py --cfg job lists them).")
    for group, schema in (("dataset", DatasetSchema), ("loss", LossSchema), ("readout", ReadoutSchema), ("model", ModelSchema)):
        node = cfg.get(group)
        if node is None:
            continue
        known = {f.name for f in dataclasses.fields(schema)}
        unknown = sorted(set(node.keys()) - known)
        if unknown:
            raise ValueError(f"unknown key(s) {unknown} in `{group}` (added with '+'?); `{group}` takes {sorted(known)}.")
    seed = cfg.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32):
        raise ValueError(f"`seed` must be an integer from 0 to 2³² − 1 = {2**32 - 1} (numpy's and Lightning's seeds), "
                         f"got {seed!r}.")
    size = cfg.get("image_size")
    if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 16):
        raise ValueError(f"`image_size` must be an integer ≥ 16 (the backbones halve it 2–5 times), got {size!r}.")
    lmax = OmegaConf.select(cfg, "model.lmax")
    if lmax is not None and lmax < 1:
        raise ValueError(f"`lmax` must be ≥ 1, got {lmax}: at L = 0 every rotation scores the same.")
    beta = OmegaConf.select(cfg, "model.so3_kernel_max_beta")
    if beta is not None and not (isinstance(beta, int | float) and not isinstance(beta, bool) and 0 < beta <= math.pi):
        raise ValueError(f"`model.so3_kernel_max_beta` must be an angle in (0, π] radians (the SO(3) kernel's support; the "
                         f"paper: π/8), got {beta!r}.")
    epochs = OmegaConf.select(cfg, "trainer.max_epochs")
    if cfg.get("task") == "train" and isinstance(epochs, int) and not isinstance(epochs, bool) and 0 <= epochs < 1:
        raise ValueError(f"`trainer.max_epochs={epochs}` trains nothing, and the run would be recorded as finished: give at "
                         f"least 1 (or trainer.max_steps), or evaluate a checkpoint with eval.py.")
    for group in ("optimizer", "scheduler"):
        node = cfg.get(group) or {}
        for key, value in node.items():
            if key.startswith("_") or key in _NOT_NUMERIC:
                continue
            if key == "total_steps" and value is None:  # one-cycle: filled in from the Trainer
                continue
            for v in (value if OmegaConf.is_list(value) else [value]):
                if isinstance(v, bool) or not isinstance(v, int | float):
                    raise ValueError(f"`{group}.{key}` must be a number, got {v!r}.")
                if key in ("lr", "weight_decay", "momentum", "eps") and v < 0:
                    raise ValueError(f"`{group}.{key}` must be ≥ 0, got {v!r}.")


def epoch_steps(class_names, models_per_class, views, val_fraction, batch_size, epochs=1) -> int:
    """``${equipose.epoch_steps:${dataset.class_names},<models per class>,<views>,${dataset.datamodule.val_fraction},${batch_size},<epochs>}``:
    the optimizer steps of ``epochs`` epochs over a rendered set of ``len(class_names)`` ×
    ``models_per_class`` × ``views`` training images, less the validation fraction (rounded as the
    split rounds it), at ``batch_size`` per step with the last batch kept (``drop_last=False``)."""
    images = len(class_names) * int(models_per_class) * int(views)
    return int(epochs) * math.ceil(round(images * (1 - float(val_fraction))) / int(batch_size))


def cuda_accelerator(accelerator) -> bool:
    """``${equipose.cuda_accelerator:${trainer.accelerator}}``: True when the run's processes use
    CUDA devices — ``gpu``/``cuda``, or ``auto`` on a machine with a CUDA device (what Lightning
    then picks). ``trainer=ddp`` turns ``sync_batchnorm`` on only then: PyTorch's SyncBatchNorm
    runs on CUDA modules only, and on the CPU (gloo) DDP trains without it."""
    if str(accelerator) in ("gpu", "cuda"):
        return True
    if str(accelerator) != "auto":
        return False
    import torch

    return torch.cuda.is_available()


def register_configs() -> None:
    cs = ConfigStore.instance()
    cs.store(name="train_schema", node=TrainSchema)
    cs.store(name="eval_schema", node=EvalSchema)
    cs.store(group="model", name="schema", node=ModelSchema)
    if not OmegaConf.has_resolver("equipose.sweep_id"):
        OmegaConf.register_new_resolver("equipose.sweep_id", sweep_id)
    if not OmegaConf.has_resolver("equipose.on_gpu"):
        OmegaConf.register_new_resolver("equipose.on_gpu", on_gpu)
    if not OmegaConf.has_resolver("equipose.cpus"):
        OmegaConf.register_new_resolver("equipose.cpus", cpus)


    if not OmegaConf.has_resolver("equipose.epoch_steps"):
        OmegaConf.register_new_resolver("equipose.epoch_steps", epoch_steps)
    if not OmegaConf.has_resolver("equipose.cuda_accelerator"):
        OmegaConf.register_new_resolver("equipose.cuda_accelerator", cuda_accelerator)
