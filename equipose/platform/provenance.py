"""What a run records about where its numbers came from: code, configuration, environment, data.

Every ``metrics.json`` (train and eval) carries

- ``git_commit`` / ``git_dirty`` — the commit of the running code, and whether tracked files
  differed from it, read once per process when the first run records it (:func:`code_version`);
- ``config`` / ``config_fingerprint`` — the resolved configuration (:func:`resolved_config`);
- ``environment`` — the library versions, CPU and threads that decide the last bits of a result
  (:func:`environment`);
- ``data_fingerprint`` — a content hash of the data folder it read (:func:`data_fingerprint`);
  a record brought to today's definition by :mod:`equipose.platform.refingerprint` also keeps
  the one it was written with (``data_fingerprint_former``).

Two runs with the same ``config_fingerprint``, ``environment`` and ``data_fingerprint`` give the
same numbers; a difference between two runs can be traced to one of the three.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import subprocess

from omegaconf import DictConfig, OmegaConf

__all__ = ["code_version", "environment", "data_fingerprint", "former_data_fingerprint", "configured_data_fingerprint",
           "run_info", "resolved_config", "ENVIRONMENT_KEYS", "DISPATCH_VARIABLES"]

ENVIRONMENT_KEYS = ("python", "torch", "numpy", "lightning", "e3nn", "cpu", "machine", "numpy_simd", "numpy_simd_baseline",
                    "npy_disable_cpu_features", "torch_cpu_capability", "torch_threads", "torch_interop_threads", "cuda", "gpu", "dispatch_variables")
"""The keys of :func:`environment`, in ``metrics.json["environment"]`` (stable)."""

DISPATCH_VARIABLES = ("ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_ENABLE_INSTRUCTIONS")
"""The environment variables that cap the SIMD level of torch's own kernels, of oneDNN (its CPU
convolutions) and of MKL (its matrix products): what makes this CPU compute as an older one does."""


def _git(*args: str, cwd: str | None = None) -> str | None:
    try:
        return subprocess.run(["git", *args], capture_output=True, text=True, check=True,
                              cwd=cwd or os.path.dirname(os.path.abspath(__file__))).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None


# a checkout's outputs and data, not its code: a worktree whose runs/ or data/ is a link to
# another checkout's (runs/README.md then reads as deleted) runs the committed code all the same
NOT_CODE = ("runs", "data")


def git_dirty(cwd: str | None = None) -> bool | None:
    """Whether tracked files of the checkout holding ``cwd`` (default: this package's) differ from
    its commit, outside :data:`NOT_CODE`; None outside a git checkout."""
    out = _git("status", "--porcelain", "--untracked-files=no", "--", ":(top)",
               *(f":(top,exclude){p}" for p in NOT_CODE), cwd=cwd)
    return None if out is None else bool(out)


@functools.lru_cache(maxsize=1)
def code_version() -> dict:
    """``{"git_commit": sha or None, "git_dirty": bool or None}`` of this package's checkout
    (dirty: a tracked file other than under ``runs/`` and ``data/`` differs, :func:`git_dirty`).

    Read when a run first records it and kept for the process (the jobs of a sweep share one
    process and run the code it loaded); ``None`` outside a git checkout (an installed wheel).
    """
    commit = _git("rev-parse", "HEAD")
    dirty = None if commit is None else git_dirty()
    return {"git_commit": commit, "git_dirty": dirty}


def _cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, ``platform.processor()`` elsewhere)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.lower().startswith(("model name", "hardware", "cpu model")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _numpy_simd() -> tuple[str | None, list[str]]:
    """The highest SIMD target numpy dispatches to on this CPU (after ``NPY_DISABLE_CPU_FEATURES``)
    and the baseline it was compiled for, from numpy's runtime CPU-feature tables."""
    try:
        from numpy._core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        try:
            from numpy.core._multiarray_umath import __cpu_baseline__, __cpu_dispatch__, __cpu_features__
        except ImportError:
            return None, []
    enabled = [t for t in __cpu_dispatch__ if __cpu_features__.get(t)]
    return (enabled[-1] if enabled else (__cpu_baseline__[-1] if __cpu_baseline__ else None)), list(__cpu_baseline__)


def environment() -> dict:
    """What decides a result's last bits besides code, configuration and data.

    Returns
    -------
    dict
        :data:`ENVIRONMENT_KEYS`: ``python``, ``torch``, ``numpy``, ``lightning``, ``e3nn``
        (versions); ``cpu`` (model name), ``machine`` (architecture); ``numpy_simd`` (the highest
        SIMD target numpy's dispatch uses here, e.g. ``X86_V4`` or ``AVX512_SKX``),
        ``numpy_simd_baseline`` (the targets it was compiled for), ``npy_disable_cpu_features``
        (the environment variable, or None); ``torch_cpu_capability`` (the SIMD level of torch's
        CPU kernels), ``torch_threads`` and ``torch_interop_threads``; ``cuda`` (torch's CUDA
        version, or None) and ``gpu`` (the first GPU's name, or None); ``dispatch_variables``
        (those of :data:`DISPATCH_VARIABLES` that are set, ``{name: value}``).
    """
    import e3nn
    import lightning
    import numpy
    import torch

    simd, baseline = _numpy_simd()
    try:
        capability = torch.backends.cpu.get_cpu_capability()
    except AttributeError:
        capability = None
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else None
    return {"python": platform.python_version(), "torch": torch.__version__, "numpy": numpy.__version__,
            "lightning": lightning.__version__, "e3nn": e3nn.__version__, "cpu": _cpu_model(), "machine": platform.machine(),
            "numpy_simd": simd, "numpy_simd_baseline": baseline,
            "npy_disable_cpu_features": os.environ.get("NPY_DISABLE_CPU_FEATURES"), "torch_cpu_capability": capability,
            "torch_threads": torch.get_num_threads(), "torch_interop_threads": torch.get_num_interop_threads(),
            "cuda": torch.version.cuda, "gpu": gpu,
            "dispatch_variables": {v: os.environ[v] for v in DISPATCH_VARIABLES if os.environ.get(v)}}


FULL_HASH_BYTES = 8 << 20  # files up to 8 MiB are hashed whole
EDGE_BYTES = 1 << 20  # of a larger file: its first and last MiB
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".gif", ".tif", ".tiff", ".webp")
_SKIPPED_NAMES = ("lock.mdb",)  # LMDB's reader table: rewritten by every reader
_SKIPPED_DIRS = ("cache",)  # ModelNet10-SO(3)'s prepared copy of its LMDB splits (equipose.data.modelnet.prepare)


def _manifest_digest(path: str, location_keys: tuple) -> tuple[int, str] | None:
    """(size, digest) of a ``render.json`` without its ``location_keys``
    (:data:`equipose.render.jobs.MANIFEST_LOCATION_KEYS`: where a meshes job read its meshes, not
    what it rendered); None where it has none (its
    bytes are hashed as any file's, so the fingerprint of a folder whose manifest records no
    location is what it always was) or is not a JSON object."""
    try:
        with open(path, encoding="utf-8") as f:
            record = json.load(f)
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or not any(k in record for k in location_keys):
        return None
    text = json.dumps({k: v for k, v in record.items() if k not in location_keys}, sort_keys=True).encode()
    return len(text), hashlib.sha256(text).hexdigest()


def _file_digest(path: str, size: int) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        if size <= FULL_HASH_BYTES:
            h.update(f.read())
        else:
            h.update(f.read(EDGE_BYTES))
            f.seek(size - EDGE_BYTES)
            h.update(f.read(EDGE_BYTES))
    return h.hexdigest()


def data_fingerprint(*roots: str | None) -> str | None:
    """A content hash (16 hex digits) of the data folders a run reads, cheap enough for every run.

    It covers, for every file under each root (symbolic links followed; hidden files, LMDB's
    ``lock.mdb`` and a ModelNet10 ``cache/`` — a copy of the LMDB — left out): its path
    relative to the root and its size; the whole content of every file of up to 8 MiB that is
    not an image (labels, manifests such as ``render.json``, ``viewID2quat.pkl``,
    ``rotations.npz``, annotations, the LMDB of a small set); the first and last MiB of larger
    ones (a large LMDB's ``data.mdb``). Image files (``.png``, ``.jpg``, …) count by path and
    size only: an image edited in place at the same size is not seen. A ``render.json`` that
    records where its meshes were read (``folder``) counts without it: the same meshes rendered
    from another checkout are the same data (a manifest without it counts by its bytes).

    Parameters
    ----------
    *roots : str or None
        Data folders (``None`` entries are skipped), e.g. a DataModule's ``root``.

    Returns
    -------
    str or None
        None when no root is a folder.
    """
    from equipose.render.jobs import MANIFEST_LOCATION_KEYS

    return _fingerprint(roots, MANIFEST_LOCATION_KEYS)


def configured_data_fingerprint(cfg: DictConfig) -> str | None:
    """:func:`data_fingerprint` of the folders a training configuration's DataModule reads
    (``dataset.datamodule.root`` and, for PASCAL3D+, ``synthetic_root``: what
    ``equipose.platform.training.data_roots`` reads off the built DataModule), before it is built;
    None where none is a folder yet (a set rendered on first use)."""
    return data_fingerprint(*(OmegaConf.select(cfg, f"dataset.datamodule.{key}", default=None)
                              for key in ("root", "synthetic_root")))


def former_data_fingerprint(*roots: str | None) -> str | None:
    """:func:`data_fingerprint` as it was defined before a ``render.json``'s ``folder`` was left
    out: every manifest counted by its bytes. The records of runs written before that carry this
    hash; :mod:`equipose.platform.refingerprint` finds them by it. Same parameters and returns."""
    return _fingerprint(roots, ())


def _fingerprint(roots: tuple, location_keys: tuple) -> str | None:
    from equipose.render.jobs import MANIFEST

    h = hashlib.sha256()
    found = False
    for root in roots:
        if not root or not os.path.isdir(root):
            continue
        found = True
        h.update(b"\0root\0")
        for folder, dirs, files in os.walk(root, followlinks=True):
            dirs[:] = sorted(d for d in dirs if not d.startswith(".") and not (folder == root and d in _SKIPPED_DIRS))
            for name in sorted(files):
                if name.startswith(".") or name in _SKIPPED_NAMES:
                    continue
                path = os.path.join(folder, name)
                try:
                    size = os.path.getsize(path)
                except OSError:  # a dangling link
                    continue
                rel = os.path.relpath(path, root).replace(os.sep, "/")
                manifest = _manifest_digest(path, location_keys) if name == MANIFEST and location_keys else None
                if manifest is not None:
                    size, digest = manifest
                else:
                    digest = "-" if name.lower().endswith(IMAGE_SUFFIXES) else _file_digest(path, size)
                h.update(f"{rel}\0{size}\0{digest}\n".encode())
    return h.hexdigest()[:16] if found else None


def run_info(cfg: DictConfig) -> dict:
    """Overrides, seed, code version (:func:`code_version`), task, name and output folder of this
    job (for ``metrics.json`` and ``failed.json``)."""
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    return {"overrides": list(hc.overrides.task), "seed": int(cfg.seed), **code_version(),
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
    for key in ("output_dir", "data_dir", "log_dir", "root_dir"):  # each is a full prefix
        if paths.get(key):
            text = text.replace(json.dumps(str(paths[key]))[1:-1], f"<{key}>")
    return json.loads(text)
