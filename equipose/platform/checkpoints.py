"""Checkpoints: writing them atomically, reading them with a clear error, loading a
:class:`PoseModule` from one, and choosing and checking the checkpoint a training run resumes
from.

:class:`AtomicCheckpointIO` is the Lightning ``CheckpointIO`` of every training run: it writes a
checkpoint to a temporary file *in the checkpoint's folder*, flushes it to disk and
``os.replace``s it, so that a kill or a full disk leaves the previous file intact (Lightning's
own save goes through a temporary file in the system temp folder, whose final move is a copy
when that is another filesystem).
"""

from __future__ import annotations

import errno
import inspect
import json
import os
import tempfile

import torch
from lightning.pytorch.plugins.io import TorchCheckpointIO

from equipose.nn.density_heads import DENSITY_HEADS

from .module import DATA_DEFAULTS, PoseModule
from .outputs import LAST, default_file_mode

__all__ = ["AtomicCheckpointIO", "read_checkpoint", "load_module", "checkpoint_inputs", "resume_path", "check_resume",
           "check_class_names", "LAST"]


class AtomicCheckpointIO(TorchCheckpointIO):
    """``torch.save`` into ``<folder>/.tmp-*``, ``fsync``, then ``os.replace`` onto the target."""

    def save_checkpoint(self, checkpoint: dict, path, storage_options=None) -> None:
        if storage_options is not None:
            raise TypeError("AtomicCheckpointIO.save_checkpoint takes no storage_options.")
        folder = os.path.dirname(os.path.abspath(str(path)))
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".ckpt", dir=folder)
        default_file_mode(fd)
        try:
            with os.fdopen(fd, "wb") as f:
                torch.save(checkpoint, f)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, str(path))
        except BaseException as err:
            if os.path.exists(tmp):
                os.remove(tmp)
            if isinstance(err, OSError) and err.errno == errno.ENOSPC:
                raise OSError(errno.ENOSPC, f"no space left to save {path}; the previous checkpoint there is "
                                            f"unchanged. Free space and resume with ckpt_path=last.") from err
            raise


LEGACY_MODEL_DEFAULTS = {"s2_filter": "spatial"}
"""Model keys added after checkpoints were written without them, with the value those checkpoints
were trained with: a checkpoint whose ``model`` lacks ``s2_filter`` has the spatial S² filter
(the only one before the harmonic filter became the default)."""


def _with_legacy_defaults(ckpt: dict) -> dict:
    """``ckpt`` with :data:`LEGACY_MODEL_DEFAULTS` filled into its model hyperparameters where absent."""
    hp = ckpt.get("hyper_parameters")
    model = hp.get("model") if isinstance(hp, dict) else None
    if isinstance(model, dict) and model.get("head", "wigner") not in DENSITY_HEADS:
        missing = {k: v for k, v in LEGACY_MODEL_DEFAULTS.items() if k not in model}
        if missing:
            ckpt = {**ckpt, "hyper_parameters": {**hp, "model": {**model, **missing}}}
    return ckpt


def read_checkpoint(path: str) -> dict:
    """A checkpoint's contents, or a ``ValueError`` naming it and the other checkpoints beside it.
    The model hyperparameters of a checkpoint older than a model key hold that key at the value it
    was trained with (:data:`LEGACY_MODEL_DEFAULTS`)."""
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
    return _with_legacy_defaults(ckpt)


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
    accepted = set(inspect.signature(PoseModule).parameters) - {"optimizer", "scheduler"}
    unknown = sorted(set(overrides) - accepted)
    if unknown:
        raise ValueError(f"load_module: unknown overrides {unknown}; accepted: {sorted(accepted)}.")
    module = PoseModule(**{**{k: hp[k] for k in accepted if k in hp}, **overrides})
    own = module.state_dict()
    mismatched = [(k, tuple(v.shape), tuple(own[k].shape)) for k, v in ckpt["state_dict"].items()
                  if k in own and hasattr(v, "shape") and tuple(v.shape) != tuple(own[k].shape)]
    if mismatched:
        key, theirs, ours = mismatched[0]
        raise ValueError(f"{path}: the weights do not fit the model its hyperparameters describe ({len(mismatched)} "
                         f"tensor(s) of another shape, first {key}: {theirs} in the file, {ours} in the model); the file "
                         f"was saved from another configuration or edited — train again, or load the checkpoint it came from.")
    result = module.load_state_dict(ckpt["state_dict"], strict=False)
    if result.missing_keys or result.unexpected_keys:
        raise ValueError(f"{path}: the weights do not match the model its hyperparameters describe (missing keys "
                         f"{result.missing_keys[:8]}, unexpected keys {result.unexpected_keys[:8]}).")
    return module


def checkpoint_inputs(hp: dict) -> tuple[int, dict]:
    """Image size and input settings (:data:`~equipose.platform.module.DATA_DEFAULTS` keys) a
    checkpoint's model was trained with, from its hyperparameters alone (no model is built)."""
    from equipose.nn import PosePredictor

    default_size = inspect.signature(PosePredictor).parameters["image_size"].default
    return (hp.get("model") or {}).get("image_size", default_size), {**DATA_DEFAULTS, **(hp.get("data") or {})}


def check_class_names(path: str, hp: dict, names, dataset: str) -> None:
    """A model with a class embedding (``model.num_classes`` > 0) is evaluated only on the class
    list it was trained on: the dataset's class indices select its embeddings, so another list
    would feed one class the embedding of another. Class-agnostic models take any list."""
    if int((hp.get("model") or {}).get("num_classes") or 0) <= 0:
        return
    trained = tuple(hp.get("class_names") or ())
    if tuple(names) != trained:
        raise ValueError(f"checkpoint {path} has a class embedding trained on the classes {list(trained)}, but dataset "
                         f"{dataset} has the classes {list(names)}: its class indices would select other classes' "
                         f"embeddings. Evaluate it on its own classes (dataset.class_names=...), or use a class-agnostic "
                         f"model (model.num_classes=0) across datasets.")


def resume_path(ckpt_path: str | None, resume: bool, out: str, finished: bool) -> str | None:
    """The checkpoint a training run resumes from.

    ``ckpt_path`` as given (``last`` = this folder's ``checkpoints/last.ckpt``), or with
    ``resume=true`` this folder's ``last.ckpt`` when an earlier, unfinished attempt left one (a
    finished run re-run with ``skip_if_done=false`` starts afresh); None to start afresh.
    """
    last = os.path.join(out, LAST)
    if ckpt_path == "last":
        if not os.path.isfile(last):
            raise FileNotFoundError(f"ckpt_path=last but {last} does not exist; resume inside the killed run's folder "
                                    f"(hydra.run.dir=<run dir>) or start without ckpt_path.")
        return last
    if ckpt_path is not None:
        if not os.path.isfile(ckpt_path):
            raise FileNotFoundError(f"ckpt_path={ckpt_path} does not exist; give a checkpoint file, or ckpt_path=last to "
                                    f"resume this run folder's {LAST}.")
        return ckpt_path
    if resume and os.path.isfile(last) and not finished:
        print(f"[equipose] resuming from {last} (an earlier attempt of this run; resume=false starts afresh)")
        return last
    return None


def _plain_eq(a, b) -> bool:
    norm = lambda x: json.loads(json.dumps(x, default=str))  # noqa: E731 - tuples and lists alike
    return norm(a) == norm(b)


def check_resume(path: str, module: PoseModule, optimizer_name: str) -> dict:
    """Resuming continues the same training: the checkpoint's hyperparameters (model, loss,
    readout, data, classes) and optimizer must be this run's.

    Returns
    -------
    dict
        ``{"global_step", "epoch"}`` of the checkpoint: where the run resumes (its record lists
        them under ``resumed``)."""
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
    return {"global_step": int(ckpt.get("global_step", 0)), "epoch": int(ckpt.get("epoch", 0))}
