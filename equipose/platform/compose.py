"""A job's configuration composed from its command-line overrides, outside a run.

The benchmarks compose the configuration they time (:func:`compose_cfg`); the report composes
two rows' resolved configurations to tell which keys a table's row setting determines
(:func:`compose_config`, :func:`equipose.report.pooling.setting_keys`): the keys in which two
rows composed from the same overrides differ are those of the setting, not of the recipe.
"""

from __future__ import annotations

import os

from .provenance import resolved_config

__all__ = ["CONF_DIR", "compose_cfg", "compose_config"]

CONF_DIR = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "conf"))


def compose_cfg(overrides: list[str], task: str = "train", root_dir: str = ".", output_dir: str = "/tmp"):
    """The configuration (a ``DictConfig``, unresolved) of ``python <task>.py <overrides>``
    outside a run: ``conf/<task>.yaml`` composed with Hydra's compose API, the structured
    schemas registered, ``paths.root_dir`` and ``paths.output_dir`` given (no Hydra run sets them).

    Raises
    ------
    hydra.errors.HydraException, omegaconf.errors.OmegaConfBaseException
        Overrides that do not compose with this checkout's ``conf/`` (an option removed since).
    """
    from hydra import compose, initialize_config_dir

    from .schema import register_configs

    register_configs()
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return compose(task, overrides=[*overrides, f"paths.root_dir={root_dir}", f"paths.output_dir={output_dir}"])


def compose_config(overrides: list[str], task: str = "train", root_dir: str | None = None) -> dict:
    """The configuration ``python <task>.py <overrides>`` would run, resolved to plain values as a
    job records it (``metrics.json["config"]``, :func:`~equipose.platform.provenance.resolved_config`).

    Parameters
    ----------
    overrides : list of str
        Hydra overrides as a job records them (``seed=0``, ``method=ipdf``, ``model/head=euler``).
    task : {"train", "eval"}
        The primary config (``conf/<task>.yaml``).
    root_dir : str, optional
        The repository root the paths resolve from (default: the working directory).

    Raises
    ------
    hydra.errors.HydraException, omegaconf.errors.OmegaConfBaseException
        As :func:`compose_cfg`.
    """
    root = os.path.abspath(root_dir or os.getcwd())
    # absolute folders, which resolved_config records as <root_dir> and <output_dir>
    return resolved_config(compose_cfg(overrides, task, root_dir=root, output_dir=os.path.join(root, "runs", "compose")))
