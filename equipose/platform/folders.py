"""The folders a run reads and writes, checked before any work.

:func:`check_data_root`: a data root that is a file or a dangling symbolic link is refused
before a DataModule renders into it or reads it. Output folders: Hydra creates a run's (or a sweep's) folder before equipose's code runs; a folder in a place
that cannot be written would stop there with a traceback. :class:`OutputFolderCheck` (a Hydra
callback, ``conf/hydra/default.yaml``) and the sweeper check the place first and stop with one
line naming the folder, the option that sets it and the fix.
"""

from __future__ import annotations

import os
import sys

from hydra.experimental.callback import Callback

__all__ = ["output_folder_problem", "exit_with", "OutputFolderCheck", "check_data_root", "check_data_dir"]


def output_folder_problem(folder: str) -> str | None:
    """Why ``folder`` cannot be created or written (its nearest existing ancestor is a file or
    is not writable), or None. Nothing is created."""
    path = os.path.abspath(folder)
    while not os.path.exists(path):
        if os.path.islink(path):
            return f"{path} is a symbolic link to {os.readlink(path)}, which does not exist"
        parent = os.path.dirname(path)
        if parent == path:
            break
        path = parent
    if not os.path.isdir(path):
        return f"{path} is a file, not a folder"
    if not os.access(path, os.W_OK | os.X_OK):
        return f"{path} cannot be written"
    return None


def exit_with(message: str, error: type = ValueError) -> None:
    """One line on stderr and exit status 1 (``HYDRA_FULL_ERROR=1``: raise ``error(message)``
    with its traceback instead)."""
    if os.environ.get("HYDRA_FULL_ERROR") == "1":
        raise error(message)
    print(f"[equipose] error: {message}", file=sys.stderr)
    sys.exit(1)


class OutputFolderCheck(Callback):
    """Hydra callback: stop a single run whose folder (``hydra.run.dir``) cannot be written
    before Hydra creates it (a sweep's folder: the sweeper checks it)."""

    def on_run_start(self, config, **kwargs) -> None:
        from hydra.core.hydra_config import HydraConfig
        from omegaconf import OmegaConf

        HydraConfig.instance().set_config(config)  # the folder's name resolves ${hydra:runtime.cwd}
        folder = OmegaConf.select(config, "hydra.run.dir")
        problem = output_folder_problem(str(folder)) if folder else None
        if problem:
            exit_with(f"the run folder {folder} cannot be created: {problem}. Choose a writable place "
                      f"(hydra.run.dir=... or paths.log_dir=...).", PermissionError)


def check_data_root(root: str | None, key: str = "dataset.datamodule.root") -> None:
    """A ``ValueError`` naming ``key`` when the data root is a file, or a symbolic link whose
    target does not exist (a missing folder is fine: a rendered set is rendered there, the
    datasets name what they miss)."""
    if not root:
        return
    if os.path.islink(root) and not os.path.exists(root):
        raise ValueError(f"{key}={root} is a symbolic link to {os.readlink(root)}, which does not exist; point the link at "
                         f"the data folder, or remove it (a rendered set missing there is rendered).")
    if os.path.exists(root) and not os.path.isdir(root):
        raise ValueError(f"{key}={root} is a file, not a folder; set {key} to the data folder (or paths.data_dir=...).")
    parent = os.path.dirname(os.path.abspath(root))
    while parent and parent != os.path.dirname(parent):  # a folder above it that is a file or a dangling link
        if os.path.islink(parent) and not os.path.exists(parent):
            raise ValueError(f"{key}={root} lies under {parent}, a symbolic link to {os.readlink(parent)}, which does not "
                             f"exist; point the link at a folder, or set paths.data_dir (or {key}) elsewhere.")
        if os.path.exists(parent):
            if not os.path.isdir(parent):
                raise ValueError(f"{key}={root} lies under {parent}, which is a file, not a folder; set paths.data_dir "
                                 f"(or {key}) to a folder.")
            break
        parent = os.path.dirname(parent)


def check_data_dir(data_dir: str | None) -> None:
    """:func:`check_data_root` of ``paths.data_dir``, the folder every dataset's root lies in."""
    check_data_root(data_dir, "paths.data_dir")
