"""Exact resume mid-epoch: the random states of the checkpoint restored at the first resumed batch."""

from __future__ import annotations

import lightning as L

from .rng import set_rng_states

__all__ = ["MidEpochResume"]


class MidEpochResume(L.Callback):
    """Restore the checkpoint's random states (``PoseModule.on_save_checkpoint``) again just
    before the first training batch of a run resumed mid-epoch.

    A mid-epoch checkpoint is written while the epoch's data iterator is open; the uninterrupted
    run goes on with that iterator, the resumed one opens a new one first — and opening a
    ``DataLoader`` iterator draws its worker seed from the global torch generator. Restoring the
    states at the first resumed batch undoes that draw, so that steps after the restart draw
    what the uninterrupted run draws (the spherical mapper's random grid subsets). The
    training sampler's position is the DataModule's part (``state_dict``: ``train_position``).
    At an epoch boundary both runs open a new iterator after the checkpoint, and the states
    restored at load (``PoseModule.on_load_checkpoint``) already agree.

    Exact for datasets that draw nothing random while loading (ModelNet10-SO(3), the rendered
    sets, SYMSOL); PASCAL3D+'s augmentation is not reproduced by a restart.
    """

    def __init__(self):
        self._states = None

    def on_load_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        position = (checkpoint.get(type(trainer.datamodule).__qualname__) or {}).get("train_position") \
            if trainer.datamodule is not None else None
        if position and position.get("start") and checkpoint.get("rng_states"):
            self._states = checkpoint["rng_states"]

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        if self._states is not None:
            set_rng_states(self._states)
            self._states = None
