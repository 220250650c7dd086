"""Threads of one job: ``threads`` in the train and eval configs.

Two jobs side by side on one machine (``hydra/launcher=parallel``, Hydra's joblib launcher) must
not each start a thread per core: they would fight over the cores. ``threads=null`` (the default)
therefore means torch's own default for a job launched alone, and the usable cores divided by the
launcher's ``n_jobs`` for a job launched in parallel. An integer sets the number outright.
"""

from __future__ import annotations

import os

import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

__all__ = ["usable_cores", "job_threads", "apply_threads"]


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _parallel_jobs() -> int:
    """``hydra.launcher.n_jobs`` of the launcher running this job; 1 outside Hydra or when serial."""
    if not HydraConfig.initialized():
        return 1
    launcher = HydraConfig.get().get("launcher") or {}
    n_jobs = launcher.get("n_jobs") if hasattr(launcher, "get") else None
    if n_jobs is None or int(n_jobs) == 1:
        return 1
    return usable_cores() if int(n_jobs) < 0 else int(n_jobs)


def job_threads(threads: int | None, cores: int | None = None, parallel_jobs: int | None = None) -> int | None:
    """The intra-op threads of this job, or None for torch's default.

    Parameters
    ----------
    threads : int or None
        The config's ``threads``: a number of threads (≥ 1), or None to derive it.
    cores, parallel_jobs : int, optional
        The usable cores and the jobs running side by side (defaults: this machine, this launcher).
    """
    if threads is not None:
        if int(threads) < 1:
            raise ValueError(f"threads={threads}: give a number of threads ≥ 1, or threads=null for the default.")
        return int(threads)
    jobs = _parallel_jobs() if parallel_jobs is None else parallel_jobs
    if jobs <= 1:
        return None
    return max(1, (usable_cores() if cores is None else cores) // jobs)


def apply_threads(cfg: DictConfig) -> int:
    """Set torch's intra-op threads from ``cfg.threads`` (see :func:`job_threads`); return the number in use."""
    n = job_threads(cfg.get("threads"))
    if n is not None:
        torch.set_num_threads(n)
    return torch.get_num_threads()
