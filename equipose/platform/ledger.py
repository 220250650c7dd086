"""The run ledger: what a run folder holds, what a job's settings are, and what a training job
does with its folder — skip it, reuse a run of the same settings, resume it, start afresh, or
refuse — decided in one place.

- :class:`RunFolder` — a run folder's file names (:data:`METRICS`, :data:`LAST`), its record
  (``metrics.json``, read once), whether it holds a finished run or a checkpoint to resume, its
  lock (:class:`~equipose.platform.outputs.RunLock`).
- :class:`Settings` — a job's resolved configuration with its fingerprint: whether a record ran
  these settings, and how another one differs (:func:`listed_differences`, the one wording of
  "key: a there, b now").
- :func:`decide_training` — the :class:`Decision` of a training job (``train.py``).

"Finished" is one definition: a record with test metrics (``"test"`` in ``metrics.json``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

from omegaconf import DictConfig

from .checkpoints import resume_path
from .outputs import (LAST, METRICS, FinishedRunError, FolderConflictError, RunLock, check_writable, config_differences,
                      config_fingerprint, is_finished, ran_these_settings, read_record)
from .provenance import configured_data_fingerprint, resolved_config

__all__ = ["METRICS", "LAST", "RunFolder", "Settings", "Decision", "decide_training", "listed_differences",
           "FolderConflictError", "FinishedRunError", "is_finished"]


def listed_differences(diff: dict, limit: int = 12) -> str:
    """``{key: (there, now)}`` → ``"key: a there, b now; …"`` (the first ``limit`` keys)."""
    return "; ".join(f"{k}: {a!r} there, {b!r} now" for k, (a, b) in list(diff.items())[:limit])


class RunFolder:
    """One run's folder and the files that say what it holds.

    Parameters
    ----------
    path : str
    """

    def __init__(self, path: str):
        self.path = path
        self.metrics_path = os.path.join(path, METRICS)
        self.last_checkpoint = os.path.join(path, LAST)
        self._record: dict | None = None

    @property
    def record(self) -> dict:
        """``metrics.json`` as a dict, read once; ``{}`` where it is missing or unreadable."""
        if self._record is None:
            self._record = read_record(self.metrics_path)
        return self._record

    def strict_record(self) -> dict | None:
        """``metrics.json`` as written, or None where there is none.

        Raises
        ------
        ValueError
            It cannot be read (named, with what to do).
        """
        if not os.path.isfile(self.metrics_path):
            return None
        try:
            with open(self.metrics_path) as f:
                data = json.load(f)
        except (OSError, ValueError) as err:
            raise ValueError(f"{self.metrics_path} cannot be read ({type(err).__name__}: {err}): it is not a run record "
                             f"this code wrote. Move it away, or choose another folder (hydra.run.dir=...).") from None
        self._record = data if isinstance(data, dict) else {}
        return data

    @property
    def has_record(self) -> bool:
        return os.path.isfile(self.metrics_path)

    @property
    def has_checkpoint(self) -> bool:
        """Whether an attempt left ``checkpoints/last.ckpt`` (a run to resume)."""
        return os.path.isfile(self.last_checkpoint)

    @property
    def resumes(self) -> list:
        """The ``resumed`` list of the record (one entry per earlier restart), else []."""
        recorded = self.record.get("resumed")
        return list(recorded) if isinstance(recorded, list) else []

    def finished_run(self, skip_if_done: bool, settings: "Settings") -> tuple[bool, dict | None]:
        """Whether the folder holds a finished run, and its results where it ran ``settings``.

        Returns
        -------
        (finished, results)
            ``results`` is ``{"val", "test"}`` of a finished run of these settings (a skip), else
            None; with ``skip_if_done`` false a finished run is re-run over (``(True, None)``).

        Raises
        ------
        FolderConflictError
            A finished run of other settings (the differing keys named).
        ValueError
            The record cannot be read, or a finished record has no configuration.
        """
        done = self.strict_record()
        if not is_finished(done):
            return False, None
        if not skip_if_done:
            print(f"[equipose] skip_if_done=false: re-running over the finished run in {self.path}")
            return True, None
        if settings.ran(done):
            print(f"[equipose] {self.metrics_path} exists: skipping (skip_if_done=false reruns)")
            return True, {"val": done.get("val", {}), "test": done["test"]}
        if not isinstance(done.get("config"), dict):
            raise ValueError(f"{self.metrics_path} holds a finished run without a configuration record, so it cannot be "
                             f"told whether it ran these settings; pass skip_if_done=false to re-run it there, or choose "
                             f"another folder.")
        raise FolderConflictError(f"{self.path} holds a finished run with other settings "
                                  f"({listed_differences(settings.differences(done))}). Nothing was changed there. Run "
                                  f"elsewhere (hydra.run.dir=..., or sweep_tag=... for a sweep) or pass skip_if_done=false "
                                  f"to replace it.")

    def lock(self) -> RunLock:
        """The folder's run lock (a context manager), once the folder is known to be writable
        (:func:`~equipose.platform.outputs.check_writable`: a clear error naming it, not one from
        deep inside the first write)."""
        self.check_writable()
        return RunLock(self.path)

    def check_writable(self) -> None:
        check_writable(self.path)

    def copying(self) -> bool:
        """Whether a copy of a shared run into this folder was interrupted."""
        from .shared_runs import copy_in_progress

        return copy_in_progress(self.path)


class Settings:
    """A job's settings: its resolved configuration and their fingerprint.

    Parameters
    ----------
    config : dict
        :func:`~equipose.platform.provenance.resolved_config` of the job.
    """

    def __init__(self, config: dict):
        self.config = config
        self.fingerprint = config_fingerprint(config)

    @classmethod
    def of(cls, cfg: DictConfig) -> Settings:
        return cls(resolved_config(cfg))

    def ran(self, record: dict) -> bool:
        """Whether ``record`` is a run of these settings (:func:`~equipose.platform.outputs.ran_these_settings`)."""
        return ran_these_settings(record, self.fingerprint, self.config)

    def differences(self, record: dict) -> dict:
        """``{key: (recorded, these)}`` against a record's configuration ({} where it has none)."""
        recorded = record.get("config")
        return config_differences(recorded, self.config) if isinstance(recorded, dict) else {}


@dataclass(frozen=True)
class Decision:
    """What a training job does with its folder.

    Attributes
    ----------
    action : {"skip", "reuse", "resume", "fresh"}
        ``skip``: the folder holds this finished run (``results``); ``reuse``: a run of the same
        settings elsewhere (``source``) is copied in; ``resume``: fit continues from ``checkpoint``;
        ``fresh``: fit starts from the initial weights. A refusal is a :class:`FolderConflictError`.
    results : dict, optional
        ``{"val", "test"}`` of the skipped run.
    source : str, optional
        The folder (a run, or a published record) a reused run is copied from.
    records_dir : str, optional
        ``paths.records_dir`` where ``reuse_records`` searched it.
    checkpoint : str, optional
        The checkpoint fit resumes from.
    settings : Settings
        The job's settings the decision was made for (its record's ``config`` and fingerprint).
    resumed : tuple
        Where the run in the folder was restarted before (its record's ``resumed``), for a resume.
    """

    action: str
    results: dict | None = None
    source: str | None = None
    records_dir: str | None = None
    checkpoint: str | None = None
    settings: Settings | None = field(default=None, compare=False)
    resumed: tuple = field(default=(), compare=False)


def _check_unfinished(cfg: DictConfig, folder: RunFolder, settings: Settings) -> None:
    """An unfinished run (killed: a record without test metrics, and ``last.ckpt``) is resumed
    automatically only by the same settings; other settings would continue its checkpoint and
    replace its record, and are refused naming the differences. ``ckpt_path=last`` resumes it
    anyway (the differences are printed); ``resume=false`` starts afresh there."""
    if not folder.has_record or not folder.has_checkpoint:
        return  # nothing to resume there
    if cfg.ckpt_path not in (None, "last") or (cfg.ckpt_path is None and not cfg.resume):
        return  # another checkpoint, or a fresh start, asked for
    diff = settings.differences(folder.record)
    if not diff:
        return
    if cfg.ckpt_path == "last":
        print(f"[equipose] ckpt_path=last: resuming {folder.path} with other settings ({listed_differences(diff)})")
        return
    raise FolderConflictError(f"{folder.path} holds an unfinished run of other settings ({listed_differences(diff)}); nothing "
                              f"was changed there. Run elsewhere (hydra.run.dir=...), resume it as it is (ckpt_path=last), or "
                              f"start afresh there (resume=false).")


def _records_dir(cfg: DictConfig) -> str:
    """``paths.records_dir``, or a ValueError naming the key where the paths config has none."""
    records = cfg.paths.get("records_dir")
    if not records:
        raise ValueError("reuse_records=true needs paths.records_dir (the published records, e.g. "
                         "paths.records_dir=results/records): add it to your paths config, or set reuse_records=false.")
    return records


def decide_training(cfg: DictConfig, folder: RunFolder, settings: Settings | None = None, check=None) -> Decision:
    """What a training job does with ``folder``: :class:`Decision`, or a refusal. ``settings``:
    the job's (default: :meth:`Settings.of` ``cfg``), returned in the decision.

    In order: a finished run of these settings is skipped (of other settings: refused); an
    unfinished one of other settings is refused (:func:`_check_unfinished`); ``check()`` runs
    (the job's own value checks, after the folder's and before any work); with ``reuse_runs`` or
    ``reuse_records``, a finished run of the same settings elsewhere is reused where this folder
    has nothing to resume; else fit resumes from the checkpoint ``ckpt_path`` / ``resume`` name
    (:func:`~equipose.platform.checkpoints.resume_path`) or starts afresh.

    Raises
    ------
    FolderConflictError
        The folder holds a run of other settings (named).
    ValueError
        Its record cannot be read, or a finished record has no configuration.
    """
    settings = Settings.of(cfg) if settings is None else settings
    finished, results = folder.finished_run(cfg.skip_if_done, settings)
    if results is not None:
        return Decision("skip", results=results, settings=settings)
    if not finished:
        _check_unfinished(cfg, folder, settings)
    if check is not None:
        check()
    if (cfg.reuse_runs or cfg.reuse_records) and not finished and (not folder.has_checkpoint or folder.copying()):
        from .shared_runs import find_finished_run

        records = _records_dir(cfg) if cfg.reuse_records else None
        source = find_finished_run(cfg.paths.log_dir, settings.fingerprint, settings.config, exclude=folder.path,
                                   records_dir=records, data=configured_data_fingerprint(cfg))
        if source is not None:
            return Decision("reuse", source=source, records_dir=records, settings=settings)
    checkpoint = resume_path(cfg.ckpt_path, cfg.resume, folder.path, finished)
    if checkpoint is None:
        return Decision("fresh", settings=settings)
    return Decision("resume", checkpoint=checkpoint, settings=settings, resumed=tuple(folder.resumes))
