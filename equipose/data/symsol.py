"""SYMSOL I and II (IPDF, Murphy et al. 2021) in the raw layout.

On disk::

    <root>/{train,test}/images/{shape}_{idx:05d}.png      224² RGB
    <root>/{train,test}/rotations.npz                     one array per shape, (N, n_equiv, 3, 3)

``rotations.npz[shape][idx]`` holds every rotation that gives the same image: 12 (tet),
24 (cube), 60 (icosa), a 1°-spaced set for the continuous symmetries of cone and cyl; SYMSOL II
(sphereX, cylO, tetX) has markers that break most symmetries.
"""

from __future__ import annotations

import os
import zipfile

import numpy as np
import torch
from torch.utils.data import Dataset

from equipose.so3 import check_rotations

from .images import decode_image, to_tensor
from .label_frame import check_label_frame, to_object_to_camera

__all__ = ["Symsol", "SYMSOL_I", "SYMSOL_II", "SHAPES", "collate_symsol"]

SYMSOL_I = ("tet", "cube", "icosa", "cone", "cyl")
SYMSOL_II = ("sphereX", "cylO", "tetX")
SHAPES = SYMSOL_I + SYMSOL_II


class Symsol(Dataset):
    """SYMSOL images with their sets of equivalent rotations.

    Parameters
    ----------
    root : str
    split : {"train", "test"}
    shapes : "I", "II" or a sequence of shape names
    views_per_shape : int, optional
        The first k images of each shape.
    image_size, normalize, channels :
        As :func:`equipose.data.images.to_tensor`.
    label_frame : {"object_to_camera", "camera_to_object"}
        What ``rotations.npz`` holds; items are always object-to-camera
        (:mod:`equipose.data.label_frame`).

    Items
    -----
    ``{"img": (3, H, W), "rot": (3, 3) the first equivalent, "rot_equiv": (n, 3, 3),
    "cls": index of the shape in SHAPES, "key": "<shape>_<idx:05d>", "index": int}``. Batch them with :func:`collate_symsol`.
    """

    def __init__(self, root: str, split: str = "train", shapes="I", views_per_shape: int | None = None,
                 image_size: int | None = None, normalize: str = "none", channels: int | None = 3,
                 label_frame: str = "object_to_camera"):
        if split not in ("train", "test"):
            raise ValueError(f"`split` must be 'train' or 'test', got {split!r}.")
        names = {"I": SYMSOL_I, "II": SYMSOL_II}.get(shapes, shapes) if isinstance(shapes, str) else tuple(shapes)
        unknown = sorted(set(names) - set(SHAPES))
        if unknown:
            raise ValueError(f"`shapes` contains unknown names {unknown}; SYMSOL has {SHAPES}.")
        folder = os.path.join(root, split)
        path = os.path.join(folder, "rotations.npz")
        if not os.path.isfile(path):
            raise FileNotFoundError(f"missing {path}; render SYMSOL with `python -m equipose.render symsol --out {root}` "
                                    f"or unpack the IPDF release there.")
        self.label_frame = check_label_frame(label_frame)
        try:
            table = np.load(path, allow_pickle=False)
            files = list(table.files)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as err:
            raise ValueError(f"{path} is not a readable rotations.npz (an npz of float arrays (N, n_equiv, 3, 3), one per "
                             f"shape): {type(err).__name__}. Re-render or re-unpack it.") from None
        self.items: list[tuple[str, int]] = []
        self.rotations: dict[str, np.ndarray] = {}
        for name in names:
            if name not in files:
                raise ValueError(f"{path} has no array {name!r} (it has {files}).")
            try:
                rots = table[name].astype(np.float32)
            except (ValueError, TypeError) as err:
                raise ValueError(f"{path}[{name!r}] is not an array of numbers ({err}); equipose loads SYMSOL without "
                                 f"pickles. Re-render or re-unpack it.") from None
            if rots.ndim != 4 or rots.shape[-2:] != (3, 3):
                raise ValueError(f"{path}[{name!r}] must have shape (N, n_equiv, 3, 3), got {rots.shape}.")
            check_rotations(torch.from_numpy(rots), f"{path}[{name!r}]", atol=1e-3)
            n = rots.shape[0] if views_per_shape is None else min(views_per_shape, rots.shape[0])
            self.rotations[name] = to_object_to_camera(rots, self.label_frame)
            self.items.extend((name, i) for i in range(n))
        self.folder, self.image_size, self.normalize, self.channels = folder, image_size, normalize, channels

    def __len__(self) -> int:
        return len(self.items)

    def key(self, i: int) -> str:
        """Item key ``<shape>_<idx:05d>`` (its image's file name without extension)."""
        name, idx = self.items[i]
        return f"{name}_{idx:05d}"

    def image_path(self, i: int) -> str:
        name, idx = self.items[i]
        return os.path.join(self.folder, "images", f"{name}_{idx:05d}.png")

    def __getitem__(self, i: int) -> dict:
        name, idx = self.items[i]
        path = self.image_path(i)
        try:
            with open(path, "rb") as f:
                data = f.read()
        except FileNotFoundError:
            raise FileNotFoundError(f"missing image {path} (listed by rotations.npz[{name!r}][{idx}]).") from None
        equiv = torch.from_numpy(self.rotations[name][idx])
        return {
            "img": to_tensor(decode_image(data, path, "RGB"), self.image_size, self.normalize, self.channels),
            "rot": equiv[0],
            "rot_equiv": equiv,
            "cls": SHAPES.index(name),
            "key": self.key(i),
            "index": i,
        }


def collate_symsol(items: list[dict]) -> dict:
    """Batch SYMSOL items whose equivalent sets differ in size: ``rot_equiv`` is padded to the
    largest set by repeating each set's first rotation, and ``n_equiv`` (B,) gives the true sizes."""
    k = max(it["rot_equiv"].shape[0] for it in items)
    padded = [torch.cat([it["rot_equiv"], it["rot_equiv"][:1].expand(k - it["rot_equiv"].shape[0], 3, 3)]) for it in items]
    return {
        "img": torch.stack([it["img"] for it in items]),
        "rot": torch.stack([it["rot"] for it in items]),
        "rot_equiv": torch.stack(padded),
        "n_equiv": torch.tensor([it["rot_equiv"].shape[0] for it in items]),
        "cls": torch.tensor([it["cls"] for it in items]),
        "index": torch.tensor([it["index"] for it in items]),
        "key": [it["key"] for it in items],
    }
