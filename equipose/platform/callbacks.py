"""Lightning callbacks of the platform: ``metrics.json`` and SO(3) distribution plots."""

from __future__ import annotations

import json
import os

import lightning as L
import torch

from equipose import so3

from .plots import close, plot_so3_distribution

__all__ = ["MetricsJson", "DistributionPlots"]


class MetricsJson(L.Callback):
    """Write ``metrics.json``: the latest validation metrics, the test metrics, and ``info``
    (overrides, seed, git commit, …) given by the entry point.

    Parameters
    ----------
    path : str
        File to write (rank zero only).
    info : dict, optional
    """

    def __init__(self, path: str, info: dict | None = None):
        self.path, self.info = path, dict(info or {})
        self.content: dict = {**self.info}

    def _write(self, trainer):
        if trainer.is_global_zero:
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            tmp = self.path + ".tmp"
            with open(tmp, "w") as f:
                json.dump(self.content, f, indent=1, sort_keys=True)
            os.replace(tmp, self.path)

    # *_end (not *_epoch_end): Lightning calls callbacks' epoch-end hooks before the module's,
    # which computes the metrics
    def on_validation_end(self, trainer, pl_module):
        if trainer.sanity_checking:
            return
        self.content.update(val=getattr(pl_module, "last_val_metrics", {}), epoch=trainer.current_epoch,
                            global_step=trainer.global_step)
        self._write(trainer)

    def on_test_end(self, trainer, pl_module):
        self.content.update(test=getattr(pl_module, "last_test_metrics", {}))
        self._write(trainer)


class DistributionPlots(L.Callback):
    """Plot the predicted distribution of the first ``num_images`` validation images at every
    validation end into ``<out_dir>/epoch<NNN>_<i>.png`` and to wandb when it is the logger.

    Parameters
    ----------
    out_dir : str
    num_images : int
    level : int
        SO(3) HEALPix grid of the plots.
    """

    def __init__(self, out_dir: str, num_images: int = 4, level: int = 3):
        self.out_dir, self.num_images, self.level = out_dir, num_images, level
        self._batch = None

    def on_validation_batch_end(self, trainer, pl_module, outputs, batch, batch_idx, dataloader_idx=0):
        if batch_idx == 0:
            self._batch = {k: v[: self.num_images] for k, v in batch.items() if torch.is_tensor(v)}

    def on_validation_epoch_end(self, trainer, pl_module):
        if trainer.sanity_checking or self._batch is None or not trainer.is_global_zero:
            return
        if pl_module.model.head.name != "wigner":
            return
        os.makedirs(self.out_dir, exist_ok=True)
        with torch.no_grad():
            raw = pl_module(self._batch["img"], self._batch["cls"]).float()
            probs = so3.grid_probabilities(raw, self.level)
        grid = so3.so3_healpix_grid(self.level)
        truths = self._batch.get("rot_equiv", self._batch["rot"])
        images = []
        for i in range(raw.shape[0]):
            path = os.path.join(self.out_dir, f"epoch{trainer.current_epoch:03d}_{i}.png")
            fig = plot_so3_distribution(probs[i].cpu(), grid, truths[i].cpu(), path, title=f"epoch {trainer.current_epoch}")
            close(fig)
            images.append(path)
        for logger in trainer.loggers:
            if type(logger).__name__ == "WandbLogger":
                logger.log_image(key="val/distributions", images=images, step=trainer.global_step)
