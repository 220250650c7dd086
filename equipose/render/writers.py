"""Writers of rendered datasets in the official on-disk layouts, so that the loaders of
:mod:`equipose.data` read them unchanged."""

from __future__ import annotations

import io
import os
import pickle

import numpy as np
from PIL import Image

__all__ = ["ModelNetLmdbWriter", "write_symsol_split", "write_pascal3d_record", "write_pascal3d_image_sets"]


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


_PASCAL_OBJECT_FIELDS = ("class", "view", "bbox", "truncated", "occluded", "difficult", "viewpoint", "cad_index")


def write_pascal3d_record(path: str, filename: str, folder: str, database: str, size: tuple[int, int], objects: list[dict],
                          size_field: str = "size") -> None:
    """A PASCAL3D+ annotation ``.mat`` as the release stores it: the MATLAB struct ``record``
    with ``filename``, ``folder``, ``database``, the image size and ``objects``, a 1 × N struct
    array whose elements have ``class``, ``view``, ``bbox`` (x1 y1 x2 y2, 1-based inclusive
    pixels), ``truncated``, ``occluded``, ``difficult``, ``cad_index`` and the nested struct
    ``viewpoint`` (``azimuth``, ``azimuth_coarse``, ``elevation``, ``elevation_coarse``, ``theta``
    in degrees, ``distance``, ``focal``, ``px``, ``py`` (1-based pixels), ``viewport``, ``error``).

    ``size_field``: ``"size"`` writes the VOC struct ``size`` (width, height, depth) of the
    release's PASCAL annotations, ``"imgsize"`` the ``[width height depth]`` vector of its
    ImageNet ones.
    """
    import scipy.io

    if size_field not in ("size", "imgsize"):
        raise ValueError(f"size_field must be 'size' or 'imgsize', got {size_field!r}.")
    objs = np.zeros((1, len(objects)), dtype=[(f, "O") for f in _PASCAL_OBJECT_FIELDS])
    for i, obj in enumerate(objects):
        for f in _PASCAL_OBJECT_FIELDS:
            objs[0, i][f] = obj[f]
    w, h = size
    record = {"filename": filename, "folder": folder, "database": database, "objects": objs}
    if size_field == "size":
        record["size"] = {"width": float(w), "height": float(h), "depth": 3.0}
    else:
        record["imgsize"] = np.array([[w, h, 3]], dtype=np.float64)
    scipy.io.savemat(path, {"record": record})


def write_pascal3d_image_sets(root: str, pascal: dict, imagenet: dict) -> None:
    """The release's image lists.

    ``pascal`` ``{split: {cls: [image id]}}`` (splits ``train``, ``val``) → VOC's
    ``PASCAL/VOCdevkit/VOC2012/ImageSets/Main/{cls}_{split}.txt``, one line per image of the
    split, ``"<id>  1"`` where the image shows ``cls`` and ``"<id> -1"`` where it does not;
    ``imagenet`` ``{split: {cls: [image id]}}`` → ``Image_sets/{cls}_imagenet_{split}.txt``,
    one id per line.
    """
    main = os.path.join(root, "PASCAL", "VOCdevkit", "VOC2012", "ImageSets", "Main")
    os.makedirs(main, exist_ok=True)
    for split, per_class in pascal.items():
        every = sorted((image_id, cls) for cls, ids in per_class.items() for image_id in ids)
        for cls in per_class:
            with open(os.path.join(main, f"{cls}_{split}.txt"), "w") as f:
                f.writelines(f"{i} {' 1' if c == cls else '-1'}\n" for i, c in every)
    sets = os.path.join(root, "Image_sets")
    os.makedirs(sets, exist_ok=True)
    for split, per_class in imagenet.items():
        for cls, ids in per_class.items():
            with open(os.path.join(sets, f"{cls}_imagenet_{split}.txt"), "w") as f:
                f.writelines(f"{i}\n" for i in ids)
