"""The sweep guard: in a multirun, a failing job is reported in its folder and the others go on."""

from __future__ import annotations

import functools
import json
import os
import traceback

from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from .outputs import FolderConflictError, RunLockedError, atomic_write_text
from .provenance import run_info

__all__ = ["guard_job", "FAILED", "FAILED_EARLIER"]

FAILED, FAILED_EARLIER = "failed.json", "failed.earlier.json"


def guard_job(fn):
    """Decorate a job function ``fn(cfg)`` (``train``, ``evaluate``).

    In a multirun, a failing job writes ``failed.json`` into its folder (the error, its
    traceback and :func:`~equipose.platform.provenance.run_info`) and returns None, so that the
    other jobs go on and Hydra finishes the sweep; a job refused because its folder holds
    another run or another process (:class:`~equipose.platform.outputs.FolderConflictError`, :class:`RunLockedError`) writes
    nothing there. A job that then runs again in that folder (the sweep re-run, the job resumed)
    renames the earlier attempt's report to ``failed.earlier.json`` — when it finishes, and when
    it fails again (its own report is then ``failed.json``) — so that ``failed.json`` always
    means "the last attempt failed" and the attempt before it is kept. In a single run the error
    propagates.
    """

    @functools.wraps(fn)
    def wrapped(cfg: DictConfig):
        multirun = HydraConfig.get().mode == RunMode.MULTIRUN
        try:
            result = fn(cfg)
        except Exception as err:  # noqa: BLE001
            if not multirun:
                raise
            out, num = HydraConfig.get().runtime.output_dir, HydraConfig.get().job.num
            if isinstance(err, FolderConflictError | RunLockedError):  # another run's folder: write nothing into it
                print(f"[equipose] job {num} not run: {err}")
                return None
            try:
                record = {"error": repr(err), "traceback": traceback.format_exc(), **run_info(cfg)}
                if os.path.isfile(os.path.join(out, FAILED)):  # an earlier attempt's report is kept, not replaced
                    os.replace(os.path.join(out, FAILED), os.path.join(out, FAILED_EARLIER))
                atomic_write_text(os.path.join(out, FAILED), json.dumps(record, indent=1, default=str))
                where = f"details in {out}/{FAILED}"
            except OSError as write_err:  # a folder that cannot be written: the report goes to the console
                where = f"{FAILED} could not be written ({write_err.strerror or write_err})"
            print(f"[equipose] job {num} failed: {err!r} ({where})")
            return None
        if multirun:
            earlier = os.path.join(HydraConfig.get().runtime.output_dir, FAILED)
            if os.path.isfile(earlier):
                os.replace(earlier, os.path.join(os.path.dirname(earlier), FAILED_EARLIER))
        return result

    return wrapped
