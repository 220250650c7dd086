"""Writers of small fixtures in the datasets' exact on-disk formats (used by the tests only)."""

import io
import os
import pickle

import lmdb
import numpy as np
from PIL import Image


def jpeg_bytes(gray: np.ndarray) -> bytes:
    """A grayscale image stored as the release stores it: a 3-channel JPEG with equal channels."""
    buf = io.BytesIO()
    Image.fromarray(np.repeat(gray[..., None], 3, axis=2)).save(buf, format="JPEG", quality=95)
    return buf.getvalue()


def write_modelnet_lmdb(root, name, entries, extra_pickle=None, raw=None):
    """``<root>/<name>.Rawjpg.lmdb`` with ``entries`` {key: (gray uint8 image, quaternion wxyz)}.

    ``raw`` {key: bytes} overrides stored values (corrupt images); ``extra_pickle`` {key: quat}
    adds pickle entries without images.
    """
    path = os.path.join(root, f"{name}.Rawjpg.lmdb")
    os.makedirs(path, exist_ok=True)
    env = lmdb.open(path, map_size=1 << 26)
    with env.begin(write=True) as txn:
        for key, (img, _) in entries.items():
            txn.put(key.encode("utf8"), (raw or {}).get(key, jpeg_bytes(img)))
    env.close()
    table = {key: list(map(float, q)) for key, (_, q) in entries.items()}
    table.update({k: list(map(float, q)) for k, q in (extra_pickle or {}).items()})
    with open(os.path.join(path, "viewID2quat.pkl"), "wb") as f:
        pickle.dump(table, f, protocol=2)  # the release was written by Python 2
    return path


def write_symsol(root, split, shapes):
    """``<root>/<split>/images/{shape}_{idx:05d}.png`` and ``rotations.npz`` from
    {shape: (list of RGB uint8 images, rotations (N, n_equiv, 3, 3))}."""
    folder = os.path.join(root, split, "images")
    os.makedirs(folder, exist_ok=True)
    for name, (images, _) in shapes.items():
        for i, img in enumerate(images):
            Image.fromarray(img).save(os.path.join(folder, f"{name}_{i:05d}.png"))
    np.savez(os.path.join(root, split, "rotations.npz"), **{n: r for n, (_, r) in shapes.items()})
