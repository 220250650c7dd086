"""The LightningModule around the pose predictors (:func:`equipose.nn.build_predictor`).

Batches are dicts with ``img``, ``rot``, ``cls`` and, for symmetric objects, ``rot_equiv``
(B, K, 3, 3) with ``n_equiv`` (B,) — losses train on one member drawn per sample and step
(``loss.symmetric=sample``, the paper's) or on the whole set (``set``), metrics take the
minimum error over the set; both mask the padding.

Labels, targets, readouts and metrics are computed in float32 outside autocast
(``trainer.precision=bf16-mixed`` autocasts the network only).

Validation and test read out rotations with the module's one :class:`equipose.so3.Readout`
(``flat`` on a grid, ``hierarchical`` or ``refine`` at a HEALPix level) and update
:class:`RotationErrorMetric`; with ``loglik_level`` set, the IPDF log-likelihood on that grid
too. Labels are object-to-camera; the network's frame is reached only through
:mod:`equipose.data.label_frame`.
"""

from __future__ import annotations

import functools

import math
import random
from enum import Enum

import lightning as L
import numpy as np
import torch
from omegaconf import DictConfig, ListConfig, OmegaConf

from equipose import so3
from equipose.so3 import check_level
from equipose.data.label_frame import label_to_network, network_to_label
from equipose.nn import build_predictor, predictor_defaults
from equipose.nn.density_heads import DENSITY_HEADS
from equipose.nn.losses import build_loss

from .functional import asymmetric_class_mean
from .metrics import DegreeFitMetric, LogLikelihoodMetric, RotationErrorMetric
from .rng import get_rng_states, set_rng_states

__all__ = ["PoseModule", "NonFiniteLossError", "DATA_DEFAULTS"]

DATA_DEFAULTS = {"normalize": "none", "channels": None}
"""How images reach the network where a caller leaves it out (``PoseModule.data``): as stored,
not normalised. ``dataset`` and ``label_frame`` have no default: every checkpoint the platform
writes records them (``conf/module/default.yaml``)."""


def compile_in_place(model: torch.nn.Module, backend="inductor") -> torch.nn.Module:
    """``model.compile(backend=...)`` (TorchDynamo, Inductor by default), falling back to eager
    execution, with a warning, for any part that fails to compile instead of stopping the run;
    returns ``model`` (its parameters and state-dict keys unchanged)."""
    import torch._dynamo

    torch._dynamo.config.suppress_errors = True
    model.compile(backend=backend)
    return model


class NonFiniteLossError(RuntimeError):
    """Raised when the training loss is NaN or infinite."""


def _plain(value):
    """OmegaConf containers and enums → plain dicts, lists and strings (recursively)."""
    if isinstance(value, DictConfig | ListConfig):
        value = OmegaConf.to_container(value, resolve=True, enum_to_str=True)
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_plain(v) for v in value)
    return value


class PoseModule(L.LightningModule):
    """Training, evaluation and prediction of a pose predictor.

    Parameters
    ----------
    model : dict
        The model configuration (:func:`equipose.nn.build_predictor`: the equivariant
        :class:`~equipose.nn.PosePredictor`, or :class:`~equipose.nn.DensityPredictor` for the
        peers' density heads).
    loss : dict
        ``name`` and keyword arguments of :func:`equipose.nn.losses.build_loss`.
    class_names : sequence of str
    optimizer, scheduler : callable, optional
        Partials (Hydra ``_partial_: true``): ``optimizer(params)``, ``scheduler(optimizer)``.
    readout : dict, optional
        Keyword arguments of :class:`equipose.so3.Readout` (method, level, grid, grid_size,
        grid_seed, top_k, …); default the hierarchical readout to level 5.
    loglik_level : int, optional
        HEALPix level of the log-likelihood grid (SYMSOL); ``None`` skips it.
    scheduler_interval : {"epoch", "step"}
    channels_last : bool
        Keep the backbone's weights and inputs in channels-last (NHWC) memory format, for the
        GPU's tensor cores (``trainer=gpu`` turns it on; a layout, not a change of numbers).
    compile : bool
        Compile the predictor (backbone, mapper, equivariant trunk and head) with
        :func:`torch.compile` when fitting starts (``module.compile=true``, ``lever=compile``),
        in place (:meth:`torch.nn.Module.compile`), so that checkpoints keep the eager key names.
        A part TorchDynamo or its backend cannot compile runs eagerly
        (``torch._dynamo.config.suppress_errors``), with a warning naming the error. The first
        steps pay the compilation (``python -m equipose.bench levers`` times it).
    symmetric_classes : sequence of str, optional
        Classes whose objects are rotationally symmetric; the metrics then add
        ``asymmetric/<metric>``, the class mean over the other classes.
    data : dict, optional
        How images reach the network — ``normalize``, ``channels`` — and where labels came
        from — ``dataset``, ``label_frame`` of its files; stored in checkpoints so that eval and
        predict feed images as in training.

    Notes
    -----
    Batch labels are object-to-camera rotations (:mod:`equipose.data.label_frame`). The network
    is trained on :func:`~equipose.data.label_frame.label_to_network` of them, and every rotation it
    produces goes back through :func:`~equipose.data.label_frame.network_to_label`
    (:meth:`predict_rotations`, :meth:`distribution`, :meth:`log_likelihood`).
    """

    def __init__(self, model: dict, loss: dict, class_names, optimizer=None, scheduler=None,
                 readout: dict | None = None, loglik_level: int | None = None, scheduler_interval: str = "epoch",
                 symmetric_classes=None, data: dict | None = None, channels_last: bool = False,
                 compile: bool = False):
        super().__init__()
        # plain Python values in the checkpoint (no OmegaConf nodes or enums: loads with weights_only=True)
        model, loss, readout, data = _plain(model), _plain(loss), _plain(readout), _plain(data)
        if model.get("head", "wigner") not in DENSITY_HEADS and "s2_filter" not in model:
            # written into every checkpoint: one without it predates the key and has the spatial
            # filter (equipose.platform.checkpoints.LEGACY_MODEL_DEFAULTS)
            model = {**model, "s2_filter": predictor_defaults()["s2_filter"][1]}
        class_names = tuple(_plain(class_names))
        symmetric_classes = None if symmetric_classes is None else tuple(_plain(symmetric_classes))
        self.save_hyperparameters(ignore=["optimizer", "scheduler"])
        self.model = build_predictor(**model)
        loss = dict(loss)
        self.loss = build_loss(loss.pop("name"), self.model.head, **loss)
        self.optimizer_factory, self.scheduler_factory = optimizer, scheduler or None  # scheduler=none is {}
        self.readout = so3.Readout(**(readout or {}))
        self.class_names = class_names
        self.loglik_level = None if loglik_level is None else check_level(loglik_level, "dataset.loglik_level")
        self.symmetric_classes = symmetric_classes
        self.channels_last = bool(channels_last)
        if self.channels_last:  # NHWC convolutions (tensor cores); the backbone's weights and its inputs
            self.model.backbone.to(memory_format=torch.channels_last)
        self.compile_model = bool(compile)
        self.data = {**DATA_DEFAULTS, **(data or {})}
        self.val_metric = RotationErrorMetric(self.class_names)
        self.test_metric = RotationErrorMetric(self.class_names)
        self.val_loglik = LogLikelihoodMetric(self.class_names)
        self.test_loglik = LogLikelihoodMetric(self.class_names)
        # the per-degree diagnostic of a Wigner-D output (the Wigner head: ours, image2sphere)
        self.test_degree_fit = (DegreeFitMetric(self.class_names, self.model.lmax)
                                if getattr(self.model.head, "name", None) == "wigner" else None)
        self.val_results: dict = {}
        self.test_results: dict = {}

    def setup(self, stage: str) -> None:
        if stage == "fit" and self.compile_model:
            compile_in_place(self.model)

    def forward(self, images: torch.Tensor, cls: torch.Tensor | None = None) -> torch.Tensor:
        """Images (B, C, H, W) → the head's raw output (B, k), network frame."""
        if self.channels_last:
            images = images.contiguous(memory_format=torch.channels_last)
        return self.model(images, cls if self.model.num_classes else None)

    @staticmethod
    def _labels(batch):
        """Ground truth (B, 3, 3) or equivalent sets (B, K, 3, 3), object-to-camera."""
        return batch.get("rot_equiv", batch["rot"])

    def _loss(self, raw: torch.Tensor, batch):
        """The loss of the raw output against the batch's labels (sets with their ``n_equiv``),
        the labels taken to the network frame in float32 outside autocast."""
        with torch.autocast(device_type=raw.device.type, enabled=False):
            labels = label_to_network(self._labels(batch).float())
        return self.loss(raw, labels, batch.get("n_equiv"))

    def _schedule_weights(self) -> None:
        """Tell a loss whose degree weights follow a schedule (``loss.weights_from``,
        :func:`equipose.nn.losses.scheduled_weights`) how far training is: global step over the
        trainer's total steps (the same point on a resumed run)."""
        wigner = getattr(self.loss, "wigner", self.loss)
        if getattr(wigner, "scheduled", False) and self._trainer is not None:
            total = max(1, int(self.trainer.estimated_stepping_batches))
            wigner.set_progress(min(1.0, self.global_step / total))

    def training_step(self, batch, batch_idx):
        self._schedule_weights()
        raw = self(batch["img"], batch["cls"])
        out = self._loss(raw, batch)
        if not torch.isfinite(out.loss):
            terms = {k: float(v) for k, v in out.terms.items()}
            bad = torch.nonzero(~torch.isfinite(out.per_sample)).flatten().tolist()
            index = batch.get("index")
            items = index[bad].tolist() if index is not None else bad
            reduction = getattr(self.loss, "reduction", None) or getattr(getattr(self.loss, "wigner", None), "reduction", None)
            hint = (f" The scalar the optimizer steps on is eq. 1 reduced by loss.reduction={reduction} "
                    f"(docs/fidelity.md: under SGD the learning rate is defined only with it);" if reduction else "")
            raise NonFiniteLossError(f"non-finite loss {float(out.loss.detach())} at global step {self.global_step} "
                                     f"(epoch {self.current_epoch}, batch {batch_idx}); dataset items {items}; terms {terms}."
                                     f"{hint} lower optimizer.lr, or set trainer.gradient_clip_val (e.g. 1.0) to keep an "
                                     f"exploratory recipe alive.")
        self.log("train/loss", out.loss, prog_bar=True, batch_size=raw.shape[0])
        for k, v in out.terms.items():
            self.log(f"train/{k}", v, batch_size=raw.shape[0])
        return out.loss

    @property
    def has_distribution(self) -> bool:
        """True when the model predicts a distribution over SO(3) (the Wigner head, IPDF, matrix
        Fisher, rotation Laplace: the head's ``has_density``); False for the regression heads."""
        return self.model.head.has_density

    @torch.no_grad()
    def predict_rotations(self, raw: torch.Tensor) -> torch.Tensor:
        """Predicted rotations (B, 3, 3), object-to-camera (the label frame), from the raw output
        (B, k): the head's :meth:`~equipose.nn.RotationHead.rotations` with the configured
        :attr:`readout` (the Wigner head and IPDF search its grid, level and top-k; matrix Fisher
        and rotation Laplace take their mode, the other heads decode)."""
        raw = raw.float()
        return network_to_label(self.model.head.rotations(raw, self.readout).to(raw.dtype))

    @torch.no_grad()
    def distribution(self, raw: torch.Tensor, level: int) -> tuple[torch.Tensor, torch.Tensor]:
        """The predicted distribution on the SO(3) HEALPix grid of ``level``.

        Returns
        -------
        probabilities : torch.Tensor
            (B, N), rows sum to 1 (the density heads: their density at each grid point times
            the cell volume π²/N, renormalised).
        rotations : torch.Tensor
            (N, 3, 3) grid rotations, object-to-camera (the label frame), so that they can be
            compared with labels.
        """
        self._require_distribution("a distribution")
        level = check_level(level, "level")
        probs = self.model.head.distribution(raw.float(), level)
        return probs, network_to_label(so3.so3_healpix_grid(level, device=raw.device))

    @torch.no_grad()
    def log_likelihood(self, raw: torch.Tensor, labels: torch.Tensor, level: int, n_equiv=None) -> torch.Tensor:
        """Log-likelihood (B,) of label rotations (B, 3, 3) or sets (B, K, 3, 3), object-to-camera.

        The Wigner head and IPDF: IPDF's protocol, the log-density of the grid cell of ``level``
        nearest to each label. Matrix Fisher and rotation Laplace: their exact log-density at the
        label (``level`` unused). Both on IPDF's measure (uniform = −2 ln π); a set's mean over
        its first ``n_equiv`` rotations (:meth:`equipose.nn.RotationHead.log_likelihood`).
        """
        self._require_distribution("a log-likelihood")
        return self.model.head.log_likelihood(raw.float(), label_to_network(labels), level, n_equiv)

    def _require_distribution(self, what: str) -> None:
        if not self.has_distribution:
            raise self.model.head.no_density_error(what)

    def _evaluate(self, batch, metric, loglik):
        raw = self(batch["img"], batch["cls"])
        with torch.autocast(device_type=raw.device.type, enabled=False):
            return self._read_out(batch, raw.float(), metric, loglik)

    def _read_out(self, batch, raw, metric, loglik):
        if not torch.isfinite(raw).all():
            raise NonFiniteLossError(f"the model's output is non-finite in evaluation (global step {self.global_step}, epoch "
                                     f"{self.current_epoch}): training diverged — lower optimizer.lr or set "
                                     f"trainer.gradient_clip_val.")
        rot = self.predict_rotations(raw)
        metric.update(rot, self._labels(batch), batch["cls"], batch.get("n_equiv"))
        if self.loglik_level is not None and self.has_distribution:
            loglik.update(self.log_likelihood(raw, self._labels(batch), self.loglik_level, batch.get("n_equiv")), batch["cls"])
        return raw, rot

    def validation_step(self, batch, batch_idx):
        raw, _ = self._evaluate(batch, self.val_metric, self.val_loglik)
        # the loss's draws (an equivalent rotation per sample, IPDF's samples) leave the training
        # stream of random numbers as it was: validating does not change what training draws
        devices = [raw.device] if raw.device.type == "cuda" else []
        with torch.random.fork_rng(devices=devices):
            self.log("val/loss", self._loss(raw, batch).loss, batch_size=raw.shape[0])

    def test_step(self, batch, batch_idx):
        raw, rot = self._evaluate(batch, self.test_metric, self.test_loglik)
        if self.test_degree_fit is not None:  # Ψ̂ against the truth's Ψ, both in the network frame
            self.test_degree_fit.update(raw.float(), label_to_network(batch["rot"].float()), batch["cls"])
        return {"rot": rot}

    def predict_step(self, batch, batch_idx, dataloader_idx=0):
        raw = self(batch["img"], batch.get("cls"))
        with torch.autocast(device_type=raw.device.type, enabled=False):
            return {"rot": self.predict_rotations(raw.float()), "raw": raw}

    def _log_metrics(self, prefix, metric, loglik, degree_fit=None):
        values = {**metric.compute(), **(loglik.compute() if self.loglik_level is not None else {})}
        metric.reset()
        loglik.reset()
        if degree_fit is not None:
            values.update(degree_fit.compute())
            degree_fit.reset()
        if self.symmetric_classes is not None:
            values.update(asymmetric_class_mean(values, self.class_names, self.symmetric_classes))
        for k, v in values.items():
            # per-class and per-degree figures: metrics.json (and the degree figure), not the logger's table
            if isinstance(v, float | int) and k != "count" and not k.startswith("per_class/") and "degree_" not in k and math.isfinite(v):
                self.log(f"{prefix}/{k}", v, sync_dist=False, rank_zero_only=False)
        return values

    def on_validation_epoch_end(self):
        self.val_results = self._log_metrics("val", self.val_metric, self.val_loglik)

    def on_test_epoch_end(self):
        self.test_results = self._log_metrics("test", self.test_metric, self.test_loglik, self.test_degree_fit)

    # Random states travel with checkpoints, so that a run resumed from an epoch-end checkpoint
    # draws the same mapper subsets and augmentations as an uninterrupted one (mid-epoch:
    # equipose.platform.resume.ExactResume restores them again where the uninterrupted run has them).
    def on_save_checkpoint(self, checkpoint: dict) -> None:
        checkpoint["rng_states"] = get_rng_states()

    def on_load_checkpoint(self, checkpoint: dict) -> None:
        states = checkpoint.get("rng_states")
        if states:
            set_rng_states(states)

    def configure_optimizers(self):
        factory = self.optimizer_factory or (lambda params: torch.optim.AdamW(params, lr=1e-3))
        optimizer = factory(self.parameters())
        if self.scheduler_factory is None:
            return optimizer
        make, interval = self.scheduler_factory, self.hparams.scheduler_interval
        if getattr(make, "keywords", {}).get("total_steps", False) is None:
            # a per-step schedule over the whole run (scheduler=onecycle: total_steps: null): the
            # Trainer's own count of optimizer steps (max_epochs × batches, limits included)
            make = functools.partial(make, total_steps=max(1, int(self.trainer.estimated_stepping_batches)))
            interval = "step"
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": make(optimizer), "interval": interval}}
