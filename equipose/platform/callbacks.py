"""Lightning callbacks of the platform: ``metrics.json``, ``predictions.csv``, SO(3)
distribution plots and a progress line per epoch. Every rotation they write or draw is
object-to-camera (the label frame)."""

from __future__ import annotations

import csv
import io
import json
import os
import sys
import time

import lightning as L
import torch

from .functional import rotation_error_deg
from .outputs import atomic_write_text
from .plots import close, plot_degree_fit, plot_error_histograms, plot_so3_distribution

__all__ = ["MetricsJson", "DistributionPlots", "PredictionsCsv", "DegreeFitPlot", "EpochProgressLine", "PREDICTION_COLUMNS"]

PREDICTION_COLUMNS = ("key", "class", *(f"r{i}{j}" for i in range(3) for j in range(3)),
                      *(f"g{i}{j}" for i in range(3) for j in range(3)), "error_deg")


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
            atomic_write_text(self.path, json.dumps(self.content, indent=1, sort_keys=True))

    # *_end (not *_epoch_end): Lightning calls callbacks' epoch-end hooks before the module's,
    # which computes the metrics
    def on_validation_end(self, trainer, pl_module):
        if trainer.sanity_checking:
            return
        self.content.update(val=pl_module.val_results, epoch=trainer.current_epoch,
                            global_step=trainer.global_step)
        self._write(trainer)

    def on_test_end(self, trainer, pl_module):
        self.content.update(test=pl_module.test_results)
        self._write(trainer)

    def record(self, trainer, **fields) -> None:
        """Add ``fields`` (e.g. the entry point's ``timing``, known only after testing) and rewrite the file."""
        self.content.update(fields)
        self._write(trainer)


def _dataset_key(dataset, i: int) -> str:
    """Item key of item i of a dataset, through ``Subset`` wrappers."""
    while hasattr(dataset, "dataset") and hasattr(dataset, "indices"):
        dataset, i = dataset.dataset, int(dataset.indices[i])
    return dataset.key(i) if hasattr(dataset, "key") else str(i)


class PredictionsCsv(L.Callback):
    """Write ``predictions.csv`` after testing: one row per test item, columns
    :data:`PREDICTION_COLUMNS` — ``key`` (the dataset's item key), ``class``, ``r00…r22`` the
    predicted rotation and ``g00…g22`` the ground truth (the first of an equivalent set), both
    row-major and object-to-camera, and ``error_deg`` (against the whole equivalent set, as the
    metrics). Under DDP the rows of every process are gathered; rank zero writes them, sorted
    by dataset index, each item once. With ``histograms`` it also writes
    ``error_histograms.png`` beside it (one panel of errors per class,
    :func:`~equipose.platform.plots.plot_error_histograms`) and logs it to wandb.

    Parameters
    ----------
    path : str
    histograms : bool
    """

    def __init__(self, path: str, histograms: bool = True):
        self.path, self.histograms = path, histograms
        self._rows: list[dict] = []

    def on_test_epoch_start(self, trainer, pl_module):
        self._rows = []

    def on_test_batch_end(self, trainer, pl_module, outputs, batch, batch_idx, dataloader_idx=0):
        rot = outputs["rot"].float()
        labels = batch.get("rot_equiv", batch["rot"]).float()
        self._rows.append({"index": batch["index"].long(), "cls": batch["cls"].long(), "rot": rot.reshape(-1, 9),
                           "gt": batch["rot"].float().reshape(-1, 9),
                           "err": rotation_error_deg(rot, labels, batch.get("n_equiv"))})

    def on_test_epoch_end(self, trainer, pl_module):
        if not self._rows:
            return
        cols = {k: torch.cat([r[k] for r in self._rows]) for k in self._rows[0]}
        if trainer.world_size > 1:
            cols = {k: pl_module.all_gather(v).flatten(0, 1) for k, v in cols.items()}
        if not trainer.is_global_zero:
            return
        # rows sorted by dataset index, each item once (DDP pads the last batches with repeats)
        rows = list({int(cols["index"][j]): j for j in torch.argsort(cols["index"].cpu()).tolist()}.values())
        dataset = trainer.test_dataloaders.dataset if hasattr(trainer.test_dataloaders, "dataset") else trainer.test_dataloaders[0].dataset
        names = pl_module.class_names
        text = io.StringIO()
        w = csv.writer(text)
        w.writerow(PREDICTION_COLUMNS)
        for j in rows:
            w.writerow([_dataset_key(dataset, int(cols["index"][j])), names[int(cols["cls"][j])],
                        *(f"{v:.6f}" for v in cols["rot"][j].tolist()), *(f"{v:.6f}" for v in cols["gt"][j].tolist()),
                        f"{float(cols['err'][j]):.4f}"])
        atomic_write_text(self.path, text.getvalue())
        if self.histograms:
            png = os.path.join(os.path.dirname(os.path.abspath(self.path)), "error_histograms.png")
            close(plot_error_histograms(cols["err"][rows].cpu().numpy(), cols["cls"][rows].cpu().numpy(), names, png,
                                        title="test errors per class (degrees)"))
            for logger in trainer.loggers:
                if type(logger).__name__ == "WandbLogger":
                    logger.log_image(key="test/error_histograms", images=[png])


class DegreeFitPlot(L.Callback):
    """After testing a Wigner-D model, draw its per-degree diagnostic (the test record's
    ``degree_*`` figures, :func:`~equipose.platform.plots.plot_degree_fit`) into ``path``: over the
    classes without rotational symmetry where the data names symmetric classes, else over all
    classes. Nothing is drawn for heads without a Wigner-D output.

    Parameters
    ----------
    path : str
    """

    def __init__(self, path: str):
        self.path = path

    def on_test_end(self, trainer, pl_module):
        results = getattr(pl_module, "test_results", {}) or {}
        lmax = getattr(pl_module.model, "lmax", None)
        if not trainer.is_global_zero or lmax is None or "degree_fit_l0" not in results:
            return
        prefix = "asymmetric/" if "asymmetric/degree_fit_l0" in results else ""
        fig = plot_degree_fit(results, lmax, prefix=prefix,
                              title=f"per-degree fit of Ψ̂ on the test set ({'classes without symmetry' if prefix else 'class mean'})")
        tmp = os.path.join(os.path.dirname(os.path.abspath(self.path)), ".tmp-" + os.path.basename(self.path))
        fig.savefig(tmp, dpi=100, format="png")
        os.replace(tmp, self.path)  # a new file: never rewrites a file another run folder may share
        close(fig)
        for logger in trainer.loggers:
            if type(logger).__name__ == "WandbLogger":
                logger.log_image(key="test/degree_fit", images=[self.path])


class DistributionPlots(L.Callback):
    """Plot the predicted distribution of the first ``num_images`` validation images at every
    validation end into ``<out_dir>/epoch<NNN>_<i>.png`` (``epoch<NNN>_step<S>_<i>.png`` when the
    trainer validates by steps, ``trainer.val_check_interval`` an int or a fraction below 1, so
    that the validations of one epoch do not overwrite each other) and to wandb when it is the
    logger.
    Distribution and ground truth are both drawn in the label frame (object-to-camera), via
    :meth:`PoseModule.distribution`.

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
        if not pl_module.has_distribution:
            return
        os.makedirs(self.out_dir, exist_ok=True)
        with torch.no_grad():
            raw = pl_module(self._batch["img"], self._batch["cls"])
        probs, grid = pl_module.distribution(raw, self.level)  # grid in the label frame, as the truths
        grid = grid.cpu()
        truths = self._batch.get("rot_equiv", self._batch["rot"])
        images, stem = [], f"epoch{trainer.current_epoch:03d}"
        interval = getattr(trainer, "val_check_interval", 1.0)
        if isinstance(interval, int) or float(interval) < 1.0:
            stem += f"_step{trainer.global_step}"
        for i in range(raw.shape[0]):
            path = os.path.join(self.out_dir, f"{stem}_{i}.png")
            fig = plot_so3_distribution(probs[i].cpu(), grid, truths[i].cpu(), path, title=f"epoch {trainer.current_epoch}")
            close(fig)
            images.append(path)
        for logger in trainer.loggers:
            if type(logger).__name__ == "WandbLogger":
                logger.log_image(key="val/distributions", images=images, step=trainer.global_step)


class EpochProgressLine(L.Callback):
    """One line per training epoch — epoch, step, mean training loss, validation median,
    time — for output that goes to a file or a pipe, where the progress bar shows nothing
    (``make demo > log``)::

        [equipose] epoch 3/50  step 120  train loss 0.8123  val median 45.21°  62.0 s (total 3.1 min, about 49.6 min left)

    Parameters
    ----------
    always : bool
        Print on a terminal too (where the progress bar already shows this); default: only when
        ``stream`` is not a terminal.
    stream : file-like, optional
        Default ``sys.stdout`` (looked up when a line is printed).
    monitor : str
        The validation metric printed as "val median" (the checkpoint's, ``val/median_deg``).

    Notes
    -----
    The training loss is the mean of the epoch's per-step losses (rank zero's batches); the
    validation median is the last value of ``monitor`` in ``trainer.callback_metrics`` (this
    epoch's validation, which Lightning runs before ``on_train_epoch_end``); "—" where no
    validation has run yet. The time left is this process's mean epoch so far times the epochs
    still to run (``trainer.max_epochs``; none is printed without it). Only rank zero prints. An epoch in which this process ran no
    training batch prints nothing: on a restart from an epoch's last checkpoint, Lightning opens
    that finished epoch again and ends it at once.
    """

    def __init__(self, always: bool = False, stream=None, monitor: str = "val/median_deg"):
        self.always, self._stream, self.monitor = bool(always), stream, monitor
        self._losses: list[float] = []
        self._batches = 0
        self._fit_start = self._epoch_start = self._first_epoch = None

    @property
    def stream(self):
        return self._stream if self._stream is not None else sys.stdout

    def _active(self, trainer) -> bool:
        if not trainer.is_global_zero or trainer.sanity_checking:
            return False
        isatty = getattr(self.stream, "isatty", None)
        return self.always or not (callable(isatty) and isatty())

    def on_fit_start(self, trainer, pl_module):
        self._fit_start = time.perf_counter()
        self._first_epoch = None

    def on_train_start(self, trainer, pl_module):
        self._first_epoch = trainer.current_epoch  # a resumed run's first epoch in this process

    def on_train_epoch_start(self, trainer, pl_module):
        self._losses, self._batches, self._epoch_start = [], 0, time.perf_counter()

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
        self._batches += 1
        loss = outputs.get("loss") if isinstance(outputs, dict) else outputs
        if torch.is_tensor(loss):
            self._losses.append(float(loss.detach()))

    def line(self, trainer) -> str:
        """This epoch's line (what :meth:`on_train_epoch_end` prints)."""
        now = time.perf_counter()
        epochs = f"/{trainer.max_epochs}" if trainer.max_epochs and trainer.max_epochs > 0 else ""
        loss = f"{sum(self._losses) / len(self._losses):.4f}" if self._losses else "—"
        val = trainer.callback_metrics.get(self.monitor)
        val = "—" if val is None else f"{float(val):.2f}°"  # a NaN prints as nan°: not hidden
        took = now - (now if self._epoch_start is None else self._epoch_start)
        total = now - (now if self._fit_start is None else self._fit_start)
        left = ""
        if trainer.max_epochs and trainer.max_epochs > 0:  # this process's mean epoch, times the epochs to go
            done = trainer.current_epoch + 1 - (self._first_epoch or 0)
            remaining = trainer.max_epochs - trainer.current_epoch - 1
            left = f", about {total / max(done, 1) * remaining / 60:.1f} min left"
        return (f"[equipose] epoch {trainer.current_epoch + 1}{epochs}  step {trainer.global_step}  train loss {loss}  "
                f"val median {val}  {took:.1f} s (total {total / 60:.1f} min{left})")

    def on_train_epoch_end(self, trainer, pl_module):
        if self._batches and self._active(trainer):
            print(self.line(trainer), file=self.stream, flush=True)
