"""Hydra's basic sweeper with a guard for equipose's deterministic sweep folders.

The same command writes into the same folder (``equipose.platform.schema.sweep_id``), so a
re-run skips finished jobs and resumes unfinished ones. A folder can still receive a sweep of
other settings — an edited ``conf/sweep/*.yaml``, or an explicit ``hydra.sweep.dir`` — and Hydra
would then overwrite its ``multirun.yaml`` before any job runs. This sweeper compares the
folder's ``multirun.yaml`` with the new sweep first (command-line overrides and swept
parameters, without paths and the run switches) and stops, naming the differences and leaving
the folder untouched, unless ``skip_if_done=false`` asks to replace it: one line
``[equipose] error: ...`` on stderr and exit status 1 (``HYDRA_FULL_ERROR=1`` raises the error
with its traceback instead). Each job's own settings are checked again by the job
(``metrics.json``'s configuration fingerprint).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import OmegaConf

from equipose.platform.folders import exit_with, output_folder_problem
from equipose.platform.outputs import HOW_A_JOB_RUNS

_IGNORED = (*HOW_A_JOB_RUNS, "ckpt_path")


@dataclass
class GuardedSweeperConf:
    _target_: str = "hydra_plugins.equipose_sweeper.guarded_sweeper.GuardedSweeper"
    max_batch_size: Optional[int] = None
    params: Optional[Dict[str, str]] = None


ConfigStore.instance().store(group="hydra/sweeper", name="equipose", node=GuardedSweeperConf, provider="equipose")


def _signature(cfg) -> tuple:
    ignored = _IGNORED if cfg.get("task") != "eval" else tuple(k for k in _IGNORED if k != "ckpt_path")  # eval: its checkpoint
    overrides = sorted(o for o in cfg.hydra.overrides.task if not o.lstrip("+~").startswith(ignored))
    params = OmegaConf.to_container(cfg.hydra.sweeper.params, resolve=False) if cfg.hydra.sweeper.get("params") else {}
    return overrides, {str(k): str(v) for k, v in (params or {}).items()}


class GuardedSweeper(BasicSweeper):
    """:class:`BasicSweeper` that refuses a sweep folder holding a sweep of other settings."""

    def sweep(self, arguments: List[str]):
        # the folder's name resolves ${hydra:runtime.cwd} (paths.root_dir): Hydra sets its config
        # only per job, so set it here for the sweep's own resolution
        HydraConfig.instance().set_config(self.config)
        folder = Path(str(self.config.hydra.sweep.dir))
        problem = output_folder_problem(str(folder))
        if problem:
            exit_with(f"the sweep folder {folder} cannot be created: {problem}. Choose a writable place "
                      f"(hydra.sweep.dir=... or paths.log_dir=...).", PermissionError)
        previous = folder / "multirun.yaml"
        if previous.is_file() and self.config.get("skip_if_done", True):
            old, new = _signature(OmegaConf.load(previous)), _signature(self.config)
            if old != new:
                gone = sorted(set(old[0]) - set(new[0])) + [f"{k}={v}" for k, v in old[1].items() if new[1].get(k) != v]
                added = sorted(set(new[0]) - set(old[0])) + [f"{k}={v}" for k, v in new[1].items() if old[1].get(k) != v]
                message = (f"{folder} holds a sweep of other settings (there: {gone or 'nothing else'}; now: "
                           f"{added or 'nothing else'}). Nothing was changed there. Give this sweep its own folder "
                           f"(sweep_tag=_v2, or hydra.sweep.dir=...) or pass skip_if_done=false to replace it.")
                exit_with(message)
        return super().sweep(arguments)
