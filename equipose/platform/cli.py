"""What ``train.py`` and ``eval.py`` do around a run: a user's error is one message."""

from __future__ import annotations

import functools
import os
import sys

from hydra.errors import InstantiationException

from .module import NonFiniteLossError
from .outputs import RunLockedError

__all__ = ["one_message_errors", "USER_ERRORS", "refuse_multirun_cfg"]

USER_ERRORS = (FileNotFoundError, FileExistsError, PermissionError, ValueError, RunLockedError, InstantiationException,
               NonFiniteLossError)


def one_message_errors(fn):
    """Run ``fn(cfg)``; a user error (missing data, a bad value, a locked folder, a recipe whose loss
    diverged) prints one line
    ``[equipose] error: ...`` and exits with status 1. ``HYDRA_FULL_ERROR=1`` shows the traceback."""

    @functools.wraps(fn)
    def wrapped(cfg):
        try:
            return fn(cfg)
        except USER_ERRORS as err:
            if os.environ.get("HYDRA_FULL_ERROR") == "1":
                raise
            message = str(err)
            if isinstance(err, InstantiationException) and err.__cause__ is not None:
                message = f"{err.__cause__}"
            print(f"[equipose] error: {message}\n(set HYDRA_FULL_ERROR=1 for the traceback)", file=sys.stderr)
            sys.exit(1)

    return wrapped


def refuse_multirun_cfg(argv=None) -> None:
    """``-m`` with ``--cfg``: Hydra prints one job's configuration, not a sweep's, and refuses the
    two together with a traceback; this says so in one line with the fix (exit status 2)."""
    args = sys.argv[1:] if argv is None else argv
    multirun = any(a in ("-m", "--multirun") for a in args)
    cfg = any(a in ("-c", "--cfg") or a.startswith("--cfg=") for a in args)
    if multirun and cfg:
        print("[equipose] error: --cfg prints one job's configuration, not a sweep's: drop -m and give one value per swept "
              "key (python train.py --cfg job experiment=... seed=0).", file=sys.stderr)
        sys.exit(2)

