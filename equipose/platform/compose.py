"""A job's resolved configuration composed from its command-line overrides, outside a run.

The report uses it to tell which configuration keys a table's row setting determines
(:func:`equipose.report.pooling.check_pooling`): the keys in which two rows composed from the
same overrides differ are those of the setting, not of the recipe.
"""

from __future__ import annotations

import os

from .provenance import resolved_config

__all__ = ["CONF_DIR", "compose_config"]

CONF_DIR = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "conf"))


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
        Overrides that no longer compose with this checkout's ``conf/`` (an option removed since).
    """
    from hydra import compose, initialize_config_dir

    from .schema import register_configs

    register_configs()
    root = os.path.abspath(root_dir or os.getcwd())
    fixed = [f"paths.root_dir={root}", f"paths.output_dir={os.path.join(root, 'runs', 'compose')}"]  # recorded as <output_dir>
    with initialize_config_dir(config_dir=CONF_DIR, version_base="1.3"):
        return resolved_config(compose(task, overrides=[*overrides, *fixed]))
