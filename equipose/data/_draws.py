"""Random draws of a dataset item that repeat: each comes from a generator seeded by the run's
seed, the epoch and the item, so that a run repeats to the digit and a resumed run draws what
the uninterrupted one would have — whichever worker process reads the item.

The epoch reaches the dataset with the index: a sampler yields :class:`EpochIndex` (an ``int``
that carries its epoch), which a :class:`EpochSubset` passes on; a plain ``int`` is epoch 0.
"""

from __future__ import annotations

import numpy as np
from torch.utils.data import Dataset

__all__ = ["EpochIndex", "EpochSubset", "item_rng"]


class EpochIndex(int):
    """An item index that knows the epoch it is drawn in (``int(i)`` the index, ``i.epoch``)."""

    epoch: int

    def __new__(cls, index: int, epoch: int = 0):
        obj = super().__new__(cls, int(index))
        obj.epoch = int(epoch)
        return obj

    def __reduce__(self):  # to worker processes with its epoch
        return EpochIndex, (int(self), self.epoch)


def item_rng(seed: int, index, salt: int = 0) -> np.random.Generator:
    """The generator of item ``index``'s draws: seeded by ``(seed, epoch, index, salt)``, the
    epoch that of an :class:`EpochIndex` (0 for a plain ``int``)."""
    return np.random.default_rng([int(seed), int(getattr(index, "epoch", 0)), int(index), int(salt)])


class EpochSubset(Dataset):
    """``torch.utils.data.Subset`` that passes an :class:`EpochIndex`'s epoch on to the dataset.

    Parameters
    ----------
    dataset : Dataset
    indices : sequence of int
        The dataset's items, in the subset's order.
    """

    def __init__(self, dataset, indices):
        self.dataset, self.indices = dataset, list(indices)

    def __len__(self) -> int:
        return len(self.indices)

    def __getitem__(self, i):
        j = self.indices[int(i)]
        return self.dataset[EpochIndex(j, getattr(i, "epoch", 0))]
