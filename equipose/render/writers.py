"""Writers of rendered datasets in the official on-disk layouts, so that the loaders of
:mod:`equipose.data` read them unchanged."""

from __future__ import annotations

import io
import os
import pickle

import numpy as np
from PIL import Image

__all__ = ["ModelNetLmdbWriter", "write_symsol_split"]


class ModelNetLmdbWriter:
    """``<root>/<name>.Rawjpg.lmdb`` with JPEG values (gray as 3 equal channels) and
    ``viewID2quat.pkl`` (latin-1 compatible pickle, protocol 2, key → (w, x, y, z))."""

    def __init__(self, root: str, name: str, map_size: int = 1 << 34):
        import lmdb

        self.path = os.path.join(root, f"{name}.Rawjpg.lmdb")
        os.makedirs(self.path, exist_ok=True)
        self._env = lmdb.open(self.path, map_size=map_size)
        self._quats: dict[str, list[float]] = {}

    def add(self, key: str, gray: np.ndarray, quaternion) -> None:
        """Encode a uint8 (H, W) image as JPEG (3 equal channels) and store it with its
        scalar-first quaternion."""
        buf = io.BytesIO()
        Image.fromarray(np.repeat(gray[..., None], 3, axis=2)).save(buf, format="JPEG", quality=95)
        self.add_encoded(key, buf.getvalue(), quaternion)

    def add_encoded(self, key: str, jpeg: bytes, quaternion) -> None:
        """Store already encoded image bytes (e.g. copied from another LMDB of the layout)."""
        with self._env.begin(write=True) as txn:
            txn.put(key.encode("utf8"), jpeg)
        self._quats[key] = [float(x) for x in quaternion]

    def close(self) -> int:
        self._env.close()
        with open(os.path.join(self.path, "viewID2quat.pkl"), "wb") as f:
            pickle.dump(self._quats, f, protocol=2)
        return len(self._quats)


def write_symsol_split(root: str, split: str, images: dict, rotations: dict) -> None:
    """``<root>/<split>/images/{shape}_{idx:05d}.png`` and ``rotations.npz`` (one
    (N, n_equiv, 3, 3) array per shape) from {shape: [RGB uint8]} and {shape: array}."""
    folder = os.path.join(root, split, "images")
    os.makedirs(folder, exist_ok=True)
    for name, imgs in images.items():
        for i, img in enumerate(imgs):
            Image.fromarray(img).save(os.path.join(folder, f"{name}_{i:05d}.png"))
    np.savez(os.path.join(root, split, "rotations.npz"), **{k: np.asarray(v, np.float32) for k, v in rotations.items()})
