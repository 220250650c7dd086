"""Exact resume: the checkpoint's random states restored where the uninterrupted run would have them."""

from __future__ import annotations

import lightning as L

from .rng import set_rng_states

__all__ = ["ExactResume"]


class ExactResume(L.Callback):
    """Restore the checkpoint's random states (``PoseModule.on_save_checkpoint``) again at the
    point of the resumed run that corresponds to the checkpoint in the uninterrupted one.

    Opening a ``DataLoader`` iterator draws its worker seed from the global torch generator, and
    a resumed run opens one more than the uninterrupted run: Lightning opens the training
    iterator of the checkpoint's epoch when it sets up the fit, even when that epoch's batches
    are all done. The states restored at load (``PoseModule.on_load_checkpoint``) are therefore
    one draw ahead by the first training batch, and every random grid subset of the spherical
    mapper after it differs. So they are restored again:

    - **mid-epoch** (the checkpoint's ``train_position`` has ``start > 0``): just before the
      first resumed batch — the uninterrupted run goes on with the iterator it had open and
      draws nothing in between;
    - **at an epoch boundary** (``start == 0``: the checkpoint of the epoch's last validation):
      at the start of the next epoch (``on_train_epoch_start`` of epoch ``train_position["epoch"]``),
      before its iterator is opened — where the uninterrupted run opens it from the same states.

    The training sampler's position is the DataModule's part (``state_dict``: ``train_position``).
    Exact for datasets that draw nothing random while loading (ModelNet10-SO(3), the rendered
    sets, SYMSOL); PASCAL3D+'s augmentation is not reproduced by a restart.
    """

    def __init__(self):
        self._states = None
        self._epoch = None  # None: restore at the first resumed batch; an int: at that epoch's start

    def on_load_checkpoint(self, trainer, pl_module, checkpoint: dict) -> None:
        position = (checkpoint.get(type(trainer.datamodule).__qualname__) or {}).get("train_position") \
            if trainer.datamodule is not None else None
        if position and checkpoint.get("rng_states"):
            self._states = checkpoint["rng_states"]
            self._epoch = None if position.get("start") else int(position.get("epoch", 0))

    def on_train_epoch_start(self, trainer, pl_module) -> None:
        if self._states is not None and self._epoch is not None and trainer.current_epoch == self._epoch:
            set_rng_states(self._states)
            self._states = None

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        if self._states is not None and self._epoch is None:
            set_rng_states(self._states)
            self._states = None
