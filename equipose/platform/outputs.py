"""Run folders that never lose or misstate work: atomic writes, one run per folder, and a
fingerprint of each run's configuration so that a re-run skips only what it would redo.

- :func:`atomic_write_text` — a text file written through a temporary file beside it and
  ``os.replace`` (checkpoints: :class:`~equipose.platform.checkpoints.AtomicCheckpointIO`).
- :class:`RunLock` — an exclusive ``flock`` on ``<run>/.lock`` holding the owner's PID; a second
  run in the same folder stops naming that PID.
- :func:`config_fingerprint` / :func:`config_differences` — a hash of the resolved configuration
  without the keys that do not change results (paths, ``hydra``, ``skip_if_done``, ``resume``,
  ``ckpt_path``, ``sweep_tag``, loggers, progress bar), stored in ``metrics.json``.
- what a job does with a folder that holds a run (skip, reuse, resume, refuse) is the run
  ledger's (:mod:`equipose.platform.ledger`).
- :func:`write_hydra_files` — ``<run>/.hydra/*.yaml``, written once a run passed its checks.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import tempfile

__all__ = ["METRICS", "LAST", "is_finished", "default_file_mode", "HOW_JOBS_RUN", "HOW_A_JOB_RUNS", "run_times", "ran_these_settings", "RunLock", "RunLockedError",
           "config_fingerprint", "config_differences", "comparable_config", "atomic_write_text",
           "write_hydra_files", "check_writable", "read_record", "FolderConflictError", "FinishedRunError"]

METRICS = "metrics.json"  # a run's record: its configuration, metrics, times and provenance
LAST = os.path.join("checkpoints", "last.ckpt")  # a run folder's latest checkpoint, relative to the folder


def is_finished(record: dict) -> bool:
    """Whether a run's record is a finished run's: it holds test metrics (the one definition of
    "finished", for the ledger and the report)."""
    return isinstance(record, dict) and "test" in record


HOW_JOBS_RUN = ("paths", "hydra", "skip_if_done", "reuse_runs", "reuse_records", "resume", "sweep_tag",
                "threads")  # threads: how fast a job runs (equipose.platform.threads), not what it computes
"""The top-level keys that say how or where a job runs, not what it computes — the one list: a
job's settings (:data:`NOT_COMPARED`) and its overrides (:data:`HOW_A_JOB_RUNS`) both leave them out."""
# the same keys as command-line overrides (prefixes: ``paths.data_dir=``, ``hydra/launcher=``,
# ``threads=``): a sweep's folder name (schema.sweep_id), the sweep guard's comparison of two
# sweeps and a table's row labels (equipose.report) leave them out
HOW_A_JOB_RUNS = tuple(f"{key}{sep}" for key in HOW_JOBS_RUN for sep in ("=", ".", "/"))
NOT_COMPARED = (*HOW_JOBS_RUN,
                "ckpt_path",  # where a training run resumes from (an evaluation compares it: what it measures)
                "logger",  # where metrics are logged
                "method")  # the name of the conf/method choice: what it sets (head, loss) is compared
NOT_COMPARED_NESTED = (("callbacks", "progress"), ("callbacks", "epoch_line"), ("trainer", "enable_progress_bar"),
                       ("trainer", "default_root_dir"),
                       ("module", "channels_last"))  # a memory layout (tested: the same numbers)
# loader processes (${equipose.cpus:N}, resolved per machine): how fast batches come, not what they hold
NOT_COMPARED_DEEP = ("dataset.datamodule.num_workers", "dataset.datamodule.in_memory",  # where images are decoded
                     # one kernel for the same update (tested: equal to float rounding)
                     "optimizer.fused", "module.optimizer.fused",
                     # which checkpoint files a run keeps, not what it computes: last.ckpt moved from
                     # the best checkpoint's save_last to a callback of its own (Lightning 2.6), and
                     # the best one is now chosen after each validation, not at the epoch's end
                     "callbacks.checkpoint.save_last", "callbacks.checkpoint.save_on_train_epoch_end",
                     "callbacks.last_checkpoint")
# keys added after runs were recorded: at their default they are left out of the comparison, so a
# record without them (an older run) and one with the default value are the same settings. Kept:
# it protects published results — the reference run of results/{grid_type,grid_level,readout}.md
# was recorded before module.compile existed, the runs of results/{levers,equivariant}.md and the
# first parametrization sweep before render.models_version did, and `make reproduce` re-run over
# them skips them instead of refusing their folders
# (and the S² filter and eq. 1's reduction: every record before them had the spatial filter and
# the batch mean of eq. 1)
NEW_KEY_DEFAULTS = (("module.compile", False), ("dataset.datamodule.views_per_model", None),
                    ("dataset.datamodule.render.models_version", 1),
                    ("model.s2_filter", "spatial"), ("module.model.s2_filter", "spatial"),
                    ("loss.reduction", "batch_mean"), ("module.loss.reduction", "batch_mean"),
                    ("loss.weights_from", None), ("module.loss.weights_from", None),
                    ("loss.weights_ramp", 0.5), ("module.loss.weights_ramp", 0.5))


def read_record(path: str) -> dict:
    """A run's ``metrics.json`` as a dict, or ``{}`` where it is missing, unreadable or not an
    object (the callers read one field of an earlier attempt's record, and go on without it)."""
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _read_json(path: str, fix: str):
    """The JSON at ``path``, or a ValueError naming it, why it cannot be read, and ``fix``."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as err:
        raise ValueError(f"{path} cannot be read ({type(err).__name__}: {err}): {fix}") from None


def run_times(folder: str) -> tuple[float | None, float | None]:
    """(start, end) of a run in seconds since the epoch.

    ``times.json`` (``{"start", "end"}``) where the folder has one — a published record, or a
    copy of a shared run, which keep the time of the training they hold — else the modification
    times of ``.hydra/config.yaml`` (written when the run starts, after its checks) and
    ``metrics.json`` (written when its test ends); ``(None, None)`` where either is missing.

    Raises
    ------
    ValueError
        ``times.json`` cannot be read, or is not ``{"start": number, "end": number}`` (named).
    """
    recorded = os.path.join(folder, "times.json")
    if os.path.isfile(recorded):
        data = _read_json(recorded, "it holds the run's start and end; re-run the job, or move its folder out of the sweep.")
        if not (isinstance(data, dict) and all(isinstance(data.get(k), (int, float, type(None))) for k in ("start", "end"))):
            raise ValueError(f"{recorded} is not {{\"start\": seconds, \"end\": seconds}}: re-run the job, or move its "
                             f"folder out of the sweep.")
        return data.get("start"), data.get("end")
    start, end = os.path.join(folder, ".hydra", "config.yaml"), os.path.join(folder, METRICS)
    if not (os.path.isfile(start) and os.path.isfile(end)):
        return None, None
    return os.path.getmtime(start), os.path.getmtime(end)


def ran_these_settings(record: dict, fingerprint: str, config: dict) -> bool:
    """Whether a run's record (``metrics.json``) is of the settings ``fingerprint`` / ``config``:
    the same fingerprint, or the same comparable configuration (a record whose fingerprint
    predates a key of :data:`NEW_KEY_DEFAULTS`, or left out fewer keys, holds another fingerprint
    for the same settings). What a re-run's skip and a shared run both mean by "the same"
    (:class:`equipose.platform.ledger.Settings`)."""
    if record.get("config_fingerprint") == fingerprint:
        return True
    return isinstance(record.get("config"), dict) and config_differences(record["config"], config) == {}


def default_file_mode(fd: int) -> None:
    """Give the file of ``fd`` the mode a plain ``open`` would (0666 less the umask): ``mkstemp``
    creates its files 0600, which would leave a run's records unreadable to the others who read
    the folder."""
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)


def atomic_write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and ``os.replace``
    (with a plain file's mode, :func:`default_file_mode`)."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
    default_file_mode(fd)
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

    def held(self) -> bool:
        """Whether a process holds the lock now (a run is being written into the folder): a
        shared lock cannot be taken. False where no run ever took it."""
        if not os.path.isfile(self.path):
            return False
        fd = os.open(self.path, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        else:
            fcntl.flock(fd, fcntl.LOCK_UN)
            return False
        finally:
            os.close(fd)


def comparable_config(cfg: dict) -> dict:
    """The resolved configuration (a plain dict) without the keys that do not change results
    (:data:`NOT_COMPARED` and its nested and deep lists, :data:`NEW_KEY_DEFAULTS` at their
    defaults, a ``views_per_model`` that selects every view of a rendered folder, the settings a
    job never reads: :data:`UNUSED_KEYS`)."""
    skip = NOT_COMPARED if cfg.get("task") != "eval" else tuple(k for k in NOT_COMPARED if k != "ckpt_path")
    out = {k: v for k, v in cfg.items() if k not in skip}  # an evaluation's checkpoint is what it measures
    for parent, key in NOT_COMPARED_NESTED:
        if isinstance(out.get(parent), dict) and key in out[parent]:
            out[parent] = {k: v for k, v in out[parent].items() if k != key}
    for dotted, default in NEW_KEY_DEFAULTS:
        out = _without_default(out, dotted.split("."), default)
    out = _without_every_view(out)
    out = _without_unused(out)
    for dotted in NOT_COMPARED_DEEP:
        out = _without_default(out, dotted.split("."), _ANY)
    return out


_ANY = object()  # _without_default: drop the key whatever it holds


def _without_every_view(cfg: dict) -> dict:
    """``cfg`` without ``dataset.datamodule.views_per_model`` where it selects every training view
    of a rendered folder (the value of ``dataset.datamodule.render.train_views``, the views the
    folder holds of each model): the first N of N views of every model is the whole training
    set, index for index (:meth:`equipose.data.ModelNet10SO3._few_shot`), so the few-shot sweep's
    full-data row and the default run are the same settings (copies along the path only)."""
    datamodule = cfg["dataset"].get("datamodule") if isinstance(cfg.get("dataset"), dict) else None
    render = datamodule.get("render") if isinstance(datamodule, dict) else None
    if not isinstance(render, dict) or render.get("train_views") is None or isinstance(datamodule.get("views_per_model"), bool):
        return cfg
    return _without_default(cfg, ["dataset", "datamodule", "views_per_model"], render["train_views"])


UNUSED_KEYS = ((("model", "head"), ("ipdf", "fisher", "laplace"), "model.s2_filter"),
               (("loss", "name"), ("dist", "nll"), "loss.weights"),
               (("loss", "name"), ("dist", "nll"), "loss.reduction"),
               (("loss", "name"), ("dist", "nll"), "loss.weights_from"),
               (("loss", "weights_from"), (None,), "loss.weights_ramp"))
"""(where, values, key): ``key`` is left out of the comparison where the key at ``where`` holds
one of ``values`` — settings the job never reads: the density heads have no S² convolution, the
distribution and likelihood losses no degree weights, a loss without a weight schedule no ramp. So a change of their defaults (the harmonic
S² filter, the readout's degree weights) leaves the runs that do not use them the same settings."""


def _without_unused(cfg: dict) -> dict:
    """``cfg`` without :data:`UNUSED_KEYS`, at the top level and in ``module`` (which holds the
    model and loss blocks the module is built from)."""
    for (parent, key), values, dotted in UNUSED_KEYS:
        for root in ((), ("module",)):
            block = cfg
            for name in (*root, parent):
                block = block.get(name) if isinstance(block, dict) else None
            if isinstance(block, dict) and block.get(key) in values:
                cfg = _without_default(cfg, [*root, *dotted.split(".")], _ANY)
    return cfg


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


def flatten_config(d, prefix=""):
    """A nested dict as ``{dotted key: value}``."""
    if isinstance(d, dict):
        out = {}
        for k, v in d.items():
            out.update(flatten_config(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: d}


def config_differences(old: dict, new: dict) -> dict:
    """``{dotted key: (old value, new value)}`` of two configurations (comparable keys only)."""
    a, b = flatten_config(comparable_config(old)), flatten_config(comparable_config(new))
    return {k: (a.get(k, "<absent>"), b.get(k, "<absent>")) for k in sorted(set(a) | set(b)) if a.get(k, "<absent>") != b.get(k, "<absent>")}


class FolderConflictError(ValueError):
    """A job's folder holds a run it must not touch — a finished run of other settings, an
    unfinished one of other settings, another task's results — and nothing was written there."""


FinishedRunError = FolderConflictError  # its earlier name, kept for callers that catch it


def check_writable(folder: str, what: str = "run folder") -> None:
    """A ``PermissionError`` / ``OSError`` naming ``folder`` and the fix when nothing can be
    written there (a read-only place), before any work that would be lost."""
    try:
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=folder)
        os.close(fd)
        os.remove(tmp)
    except OSError as err:
        raise PermissionError(f"the {what} {folder} cannot be written ({err.strerror or err}); choose a writable one "
                              f"(hydra.run.dir=..., hydra.sweep.dir=... or paths.log_dir=...).") from None


def write_hydra_files(cfg, out: str) -> None:
    """``<out>/.hydra/{config,overrides,hydra}.yaml`` — written by equipose once a run passes its
    checks (``hydra.output_subdir`` is off), so that a refused re-run leaves a finished run's
    record as it was."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    folder = os.path.join(out, ".hydra")
    body = OmegaConf.create({k: cfg[k] for k in cfg if k != "hydra"})
    atomic_write_text(os.path.join(folder, "config.yaml"), OmegaConf.to_yaml(body))
    hc = HydraConfig.get()
    atomic_write_text(os.path.join(folder, "overrides.yaml"), OmegaConf.to_yaml(OmegaConf.create(list(hc.overrides.task))))
    atomic_write_text(os.path.join(folder, "hydra.yaml"), OmegaConf.to_yaml(OmegaConf.create({"hydra": hc})))
