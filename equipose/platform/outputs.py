"""Run folders that never lose or misstate work: atomic checkpoint writes, one run per folder,
and a fingerprint of each run's configuration so that a re-run skips only what it would redo.

- :class:`AtomicCheckpointIO` — Lightning ``CheckpointIO`` that writes a checkpoint to a
  temporary file *in the checkpoint's folder*, flushes it to disk and ``os.replace``s it: a kill
  or a full disk leaves the previous file intact (Lightning's own save goes through a temporary
  file in the system temp folder, whose final move is a copy when that is another filesystem).
- :class:`RunLock` — an exclusive ``flock`` on ``<run>/.lock`` holding the owner's PID; a second
  run in the same folder stops naming that PID.
- :func:`config_fingerprint` / :func:`config_differences` — a hash of the resolved configuration
  without the keys that do not change results (paths, ``hydra``, ``skip_if_done``, ``resume``,
  ``ckpt_path``, ``sweep_tag``, loggers, progress bar), stored in ``metrics.json``.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import tempfile

import torch
from lightning.pytorch.plugins.io import TorchCheckpointIO

__all__ = ["AtomicCheckpointIO", "RunLock", "RunLockedError", "config_fingerprint", "config_differences",
           "comparable_config", "atomic_write_text"]

NOT_COMPARED = ("paths", "hydra", "skip_if_done", "resume", "ckpt_path", "sweep_tag", "logger")
NOT_COMPARED_NESTED = (("callbacks", "progress"), ("callbacks", "epoch_line"), ("trainer", "enable_progress_bar"),
                       ("trainer", "default_root_dir"),
                       ("module", "channels_last"))  # a memory layout (tested: the same numbers)
# loader processes (${equipose.cpus:N}, resolved per machine): how fast batches come, not what they hold
NOT_COMPARED_DEEP = ("dataset.datamodule.num_workers",)
# keys added after runs were recorded: at their default they are left out of the comparison, so a
# record without them (an older run) and one with the default value are the same settings
NEW_KEY_DEFAULTS = (("module.compile", False), ("dataset.datamodule.views_per_model", None),
                    ("dataset.datamodule.render.models_version", 1))


def atomic_write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and ``os.replace``."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


class AtomicCheckpointIO(TorchCheckpointIO):
    """``torch.save`` into ``<folder>/.tmp-*``, ``fsync``, then ``os.replace`` onto the target."""

    def save_checkpoint(self, checkpoint: dict, path, storage_options=None) -> None:
        if storage_options is not None:
            raise TypeError("AtomicCheckpointIO.save_checkpoint takes no storage_options.")
        folder = os.path.dirname(os.path.abspath(str(path)))
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".ckpt", dir=folder)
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


class RunLockedError(RuntimeError):
    """Another process holds the run folder."""


class RunLock:
    """Exclusive lock of a run folder for the lifetime of a run (a context manager).

    Only the run's global rank zero takes it: the other processes of a multi-process run (DDP
    ranks that Lightning or a cluster launches with ``LOCAL_RANK`` / ``RANK`` / ``SLURM_PROCID``)
    share the folder with it.

    Parameters
    ----------
    folder : str
    """

    def __init__(self, folder: str):
        self.path = os.path.join(folder, ".lock")
        self._fd = None

    def __enter__(self) -> "RunLock":
        from lightning.pytorch.utilities.rank_zero import rank_zero_only

        if getattr(rank_zero_only, "rank", 0) != 0:
            return self  # another process of the same run
        os.makedirs(os.path.dirname(self.path), exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.read(fd, 64).decode(errors="replace").strip() or "unknown"
            os.close(fd)
            raise RunLockedError(f"another run (PID {owner}) is writing into {os.path.dirname(self.path)}; wait for it to "
                                 f"finish or choose another output folder (hydra.run.dir=...).") from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self._fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def comparable_config(cfg: dict) -> dict:
    """The resolved configuration (a plain dict) without the keys that do not change results."""
    skip = NOT_COMPARED if cfg.get("task") != "eval" else tuple(k for k in NOT_COMPARED if k != "ckpt_path")
    out = {k: v for k, v in cfg.items() if k not in skip}  # an evaluation's checkpoint is what it measures
    for parent, key in NOT_COMPARED_NESTED:
        if isinstance(out.get(parent), dict) and key in out[parent]:
            out[parent] = {k: v for k, v in out[parent].items() if k != key}
    for dotted, default in NEW_KEY_DEFAULTS:
        out = _without_default(out, dotted.split("."), default)
    for dotted in NOT_COMPARED_DEEP:
        out = _without_default(out, dotted.split("."), _ANY)
    return out


_ANY = object()  # _without_default: drop the key whatever it holds


def _without_default(d: dict, path: list[str], default) -> dict:
    """``d`` without the key at ``path`` where it holds ``default`` (copies along the path only)."""
    head, rest = path[0], path[1:]
    if not isinstance(d, dict) or head not in d:
        return d
    if rest:
        return {**d, head: _without_default(d[head], rest, default)}
    return {k: v for k, v in d.items() if k != head} if default is _ANY or d[head] == default else d


def config_fingerprint(cfg: dict) -> str:
    """sha256 (16 hex digits) of :func:`comparable_config`, key order independent."""
    text = json.dumps(comparable_config(cfg), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _flatten(d, prefix=""):
    if isinstance(d, dict):
        out = {}
        for k, v in d.items():
            out.update(_flatten(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: d}


def config_differences(old: dict, new: dict) -> dict:
    """``{dotted key: (old value, new value)}`` of two configurations (comparable keys only)."""
    a, b = _flatten(comparable_config(old)), _flatten(comparable_config(new))
    return {k: (a.get(k, "<absent>"), b.get(k, "<absent>")) for k in sorted(set(a) | set(b)) if a.get(k, "<absent>") != b.get(k, "<absent>")}
