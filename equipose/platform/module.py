"""The LightningModule around :class:`equipose.nn.PosePredictor`.

Batches are dicts with ``img``, ``rot``, ``cls`` and, for symmetric objects, ``rot_equiv``
(B, K, 3, 3) with ``n_equiv`` (B,) — losses take the minimum over the set (padding repeats a
member, which changes no minimum), metrics mask the padding.

Validation and test read out rotations with the configured readout (``flat`` on a grid,
``hierarchical`` or ``refine`` at a HEALPix level) and update :class:`RotationErrorMetric`;
with ``loglik_level`` set, the IPDF log-likelihood on that grid too.
"""

from __future__ import annotations

import math
import random

import lightning as L
import numpy as np
import torch

from equipose import so3
from equipose.nn import PosePredictor
from equipose.nn.losses import build_loss

from .functional import asymmetric_class_mean
from .metrics import LogLikelihoodMetric, RotationErrorMetric

__all__ = ["PoseModule", "NonFiniteLossError"]


class NonFiniteLossError(RuntimeError):
    """Raised when the training loss is NaN or infinite."""


class PoseModule(L.LightningModule):
    """Training, evaluation and prediction of a pose predictor.

    Parameters
    ----------
    model : dict
        Keyword arguments of :class:`~equipose.nn.PosePredictor`.
    loss : dict
        ``name`` and keyword arguments of :func:`equipose.nn.losses.build_loss`.
    optimizer, scheduler : callable, optional
        Partials (Hydra ``_partial_: true``): ``optimizer(params)``, ``scheduler(optimizer)``.
    readout : dict
        ``method`` (flat | hierarchical | refine), ``level``, and for ``flat`` optionally a
        ``grid`` (kind, level/size, seed) of :func:`equipose.so3.so3_grid`.
    class_names : sequence of str
    loglik_level : int, optional
        HEALPix level of the log-likelihood grid (SYMSOL); ``None`` skips it.
    invert_labels : bool
        Train the network on ``Rᵀ`` and transpose its predictions back. The equivariant trunk
        maps a rotation g of its S² input to ``Ψ^l → Ψ^l D^l(g)ᵀ``, i.e. ``flat_wigner(X) →
        flat_wigner(X gᵀ)``, while an in-plane turn g of the image changes an object-to-camera
        label R (equipose's rendered sets and PASCAL3D+ conversion) to ``g R``: the target
        consistent with the trunk is therefore ``flat_wigner(Rᵀ)``. Leave it off for labels that
        already transform on the right (image2sphere's ModelNet10-SO(3) use).
    symmetric_classes : sequence of str, optional
        Classes whose objects are rotationally symmetric; the metrics then add
        ``asymmetric/<metric>``, the class mean over the other classes. ``None`` (default) asks
        the trainer's DataModule (``symmetric_classes`` of a rendered set, from its record).
    """

    def __init__(self, model: dict, loss: dict, class_names, optimizer=None, scheduler=None,
                 readout: dict | None = None, loglik_level: int | None = None, scheduler_interval: str = "epoch",
                 invert_labels: bool = False, symmetric_classes=None):
        super().__init__()
        self.save_hyperparameters(ignore=["optimizer", "scheduler"])
        self.model = PosePredictor(**model)
        loss = dict(loss)
        self.loss = build_loss(loss.pop("name"), self.model.head, **loss)
        self.optimizer_factory, self.scheduler_factory = optimizer, scheduler
        self.readout_cfg = {"method": "hierarchical", "level": 4, **(readout or {})}
        self.class_names = tuple(class_names)
        self.loglik_level = loglik_level
        self.invert_labels = invert_labels
        self.symmetric_classes = None if symmetric_classes is None else tuple(symmetric_classes)
        self.val_metric = RotationErrorMetric(self.class_names)
        self.test_metric = RotationErrorMetric(self.class_names)
        self.val_loglik = LogLikelihoodMetric(self.class_names)
        self.test_loglik = LogLikelihoodMetric(self.class_names)

    def forward(self, images: torch.Tensor, cls: torch.Tensor | None = None) -> torch.Tensor:
        return self.model(images, cls if self.model.num_classes else None)

    @staticmethod
    def _labels(batch):
        """Ground truth (B, 3, 3) or equivalent sets (B, K, 3, 3), in the dataset's label frame."""
        return batch.get("rot_equiv", batch["rot"])

    def _targets(self, batch):
        """What the network is trained on: the labels, transposed with ``invert_labels``."""
        labels = self._labels(batch)
        return labels.transpose(-1, -2) if self.invert_labels else labels

    def training_step(self, batch, batch_idx):
        raw = self(batch["img"], batch["cls"])
        out = self.loss(raw, self._targets(batch))
        if not torch.isfinite(out.loss):
            terms = {k: float(v) for k, v in out.terms.items()}
            bad = torch.nonzero(~torch.isfinite(out.per_sample)).flatten().tolist()
            index = batch.get("index")
            items = index[bad].tolist() if index is not None else bad
            raise NonFiniteLossError(f"non-finite loss {float(out.loss)} at global step {self.global_step} "
                                     f"(epoch {self.current_epoch}, batch {batch_idx}); dataset items {items}; terms {terms}.")
        self.log("train/loss", out.loss, prog_bar=True, batch_size=raw.shape[0])
        for k, v in out.terms.items():
            self.log(f"train/{k}", v, batch_size=raw.shape[0])
        return out.loss

    def rotations(self, raw: torch.Tensor) -> torch.Tensor:
        """Predicted rotations (B, 3, 3) in the label frame, with the configured readout."""
        if self.model.head.name != "wigner":
            rot = self.model.head.to_rotation(raw)
        elif self.readout_cfg["method"] == "flat" and self.readout_cfg.get("grid"):
            rot = so3.readout_flat(raw, self._flat_grid(raw.device))[0]
        else:
            rot = so3.readout(raw, self.model.lmax, self.readout_cfg["method"], self.readout_cfg["level"])[0]
        return rot.transpose(-1, -2) if self.invert_labels else rot

    def _flat_grid(self, device) -> so3.SO3Grid:
        """The configured readout grid, built once per device (millions of rotations)."""
        cached = getattr(self, "_grid_cache", None)
        if cached is None or cached[0] != device:
            self._grid_cache = (device, so3.so3_grid(**self.readout_cfg["grid"], device=device))
        return self._grid_cache[1]

    def _evaluate(self, batch, metric, loglik):
        raw = self(batch["img"], batch["cls"])
        rot = self.rotations(raw.float())
        metric.update(rot, self._labels(batch), batch["cls"], batch.get("n_equiv"))
        if self.loglik_level is not None and self.model.head.name == "wigner":
            ll = so3.log_likelihood(raw.float(), self._targets(batch), self.loglik_level, n_equiv=batch.get("n_equiv"))
            loglik.update(ll, batch["cls"])
        return raw, rot

    def validation_step(self, batch, batch_idx):
        raw, _ = self._evaluate(batch, self.val_metric, self.val_loglik)
        self.log("val/loss", self.loss(raw, self._targets(batch)).loss, batch_size=raw.shape[0])

    def test_step(self, batch, batch_idx):
        self._evaluate(batch, self.test_metric, self.test_loglik)

    def predict_step(self, batch, batch_idx, dataloader_idx=0):
        raw = self(batch["img"], batch.get("cls"))
        return {"rot": self.rotations(raw.float()), "raw": raw}

    def _log_metrics(self, prefix, metric, loglik):
        values = {**metric.compute(), **(loglik.compute() if self.loglik_level is not None else {})}
        metric.reset()
        loglik.reset()
        symmetric = self.symmetric_classes
        if symmetric is None and self._trainer is not None:
            symmetric = getattr(self._trainer.datamodule, "symmetric_classes", None)
        if symmetric is not None:
            values.update(asymmetric_class_mean(values, self.class_names, symmetric))
        for k, v in values.items():
            if isinstance(v, float | int) and k != "count" and not k.startswith("per_class/") and math.isfinite(v):  # per-class figures: metrics.json
                self.log(f"{prefix}/{k}", v, sync_dist=False, rank_zero_only=False)
        return values

    def on_validation_epoch_end(self):
        self.last_val_metrics = self._log_metrics("val", self.val_metric, self.val_loglik)

    def on_test_epoch_end(self):
        self.last_test_metrics = self._log_metrics("test", self.test_metric, self.test_loglik)

    # Random states travel with checkpoints, so that a run resumed from an epoch-end checkpoint
    # draws the same mapper subsets and augmentations as an uninterrupted one.
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        name, keys, pos, has_gauss, gauss = np.random.get_state()
        checkpoint["rng_states"] = {"torch": torch.get_rng_state(), "python": random.getstate(),
                                    "numpy": [name, torch.from_numpy(keys.astype(np.int64)), int(pos), int(has_gauss), float(gauss)]}

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        states = checkpoint.get("rng_states")
        if states:
            torch.set_rng_state(states["torch"])
            name, keys, pos, has_gauss, gauss = states["numpy"]
            np.random.set_state((name, keys.numpy().astype(np.uint32), pos, has_gauss, gauss))
            random.setstate(states["python"])

    def configure_optimizers(self):
        factory = self.optimizer_factory or (lambda params: torch.optim.AdamW(params, lr=1e-3))
        optimizer = factory(self.parameters())
        if self.scheduler_factory is None:
            return optimizer
        return {"optimizer": optimizer,
                "lr_scheduler": {"scheduler": self.scheduler_factory(optimizer), "interval": self.hparams.scheduler_interval}}
