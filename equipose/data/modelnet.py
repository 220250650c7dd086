"""ModelNet10-SO(3) (Liao et al.) in its official LMDB release, image2sphere's npz files, and
a fast local cache.

On disk (official release)::

    <root>/train_100V.Rawjpg.lmdb/   LMDB: key "bathtub_0107.v001" → JPEG (224², gray as 3 equal channels)
    <root>/train_100V.Rawjpg.lmdb/viewID2quat.pkl   latin-1 pickle: key → quaternion (w, x, y, z)
    <root>/train_20V.Rawjpg.lmdb/, <root>/test_20V.Rawjpg.lmdb/   the same

CAD id = key before the ``.``; class = CAD id up to its last ``_`` (``night_stand_0001``).
image2sphere's conversion: ``<root>/modelnet10_{train,limited_train,test}.npz`` with ``imgs``
(N, 224, 224, 1) uint8, ``rots`` (N, 3, 3), ``cat_ids`` (N,).

``python -m equipose.data.modelnet prepare <root>`` converts each LMDB into
``<root>/cache/<split>/``: ``images.npy`` (N, H, W) uint8 (memory-mapped by the loader, shared
by workers), ``index.npz`` (keys, CAD ids, class ids, rotations) and ``meta.json``; it verifies
that every pickle entry has an image. The loader prefers the cache, then the LMDB, then npz.

Rotation labels: the release's quaternions as matrices, object-to-camera (the rotation applied
to the CAD model in front of the fixed camera), equipose's one label frame
(:mod:`equipose.data.label_frame`); ``label_frame="camera_to_object"`` transposes a folder that
stores the inverse.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import sys
from dataclasses import dataclass

import numpy as np
import torch
from torch.utils.data import Dataset

from equipose import so3
from equipose.so3 import check_rotations

from ._lmdb import LmdbReader, close_lmdb_environments
from .images import decode_image, to_tensor
from .label_frame import check_label_frame, to_object_to_camera

__all__ = ["ModelNet10SO3", "SplitIndex", "CLASSES", "SPLITS", "FEW_SHOT_VIEWS", "prepare", "parse_key", "read_quaternions",
           "close_lmdb_environments"]

CLASSES = ("bathtub", "bed", "chair", "desk", "dresser", "monitor", "night_stand", "sofa", "table", "toilet")
SPLITS = {"train": "train_100V", "train_20V": "train_20V", "test": "test_20V"}
NPZ_FILES = {"train": "modelnet10_train.npz", "train_20V": "modelnet10_limited_train.npz", "test": "modelnet10_test.npz"}
FEW_SHOT_VIEWS = (3, 5, 10, 20, 30, 40, 50, 70, 90, 100)
PREPARE = "python -m equipose.data.modelnet prepare <root>"


def parse_key(key: str) -> tuple[str, str]:
    """``"night_stand_0001.v017"`` → (CAD id ``"night_stand_0001"``, class ``"night_stand"``)."""
    cad = key.split(".")[0]
    if "_" not in cad:
        raise ValueError(f"ModelNet10-SO(3) key {key!r} is not of the form <class>_<id>.v<view>.")
    return cad, cad.rsplit("_", 1)[0]


def lmdb_dir(root: str, split: str) -> str:
    if split not in SPLITS:
        raise ValueError(f"`split` must be one of {tuple(SPLITS)}, got {split!r}.")
    return os.path.join(root, f"{SPLITS[split]}.Rawjpg.lmdb")


def read_quaternions(path: str) -> dict[str, np.ndarray]:
    """Read ``viewID2quat.pkl`` (latin-1 pickle of key → scalar-first quaternion)."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"missing {path}: the ModelNet10-SO(3) LMDB folder must contain viewID2quat.pkl.")
    with open(path, "rb") as f:
        try:
            table = pickle.load(f, encoding="latin1")
        except Exception as err:  # noqa: BLE001 - any unpickling failure is a corrupt file
            raise ValueError(f"{path} is not a readable latin-1 pickle ({err}).") from err
    if not isinstance(table, dict):
        raise ValueError(f"{path} must hold a dict of key → quaternion, got {type(table).__name__}.")
    out = {}
    for k, v in table.items():
        try:
            q = np.asarray(v, dtype=np.float64)
        except (TypeError, ValueError):
            q = np.zeros(0)
        if q.shape != (4,):
            raise ValueError(f"{path}: the quaternion of {k!r} must be 4 numbers (w, x, y, z), got {v!r}.")
        out[str(k)] = q
    return out


def lmdb_fingerprint(src: str) -> dict:
    """What a prepared cache was built from: size and mtime of ``data.mdb`` and a sha256 of
    ``viewID2quat.pkl`` (labels edited after ``prepare`` make the cache stale)."""
    import hashlib

    mdb = os.path.join(src, "data.mdb")
    with open(os.path.join(src, "viewID2quat.pkl"), "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    st = os.stat(mdb) if os.path.isfile(mdb) else None
    return {"data_mdb_bytes": st.st_size if st else None, "data_mdb_mtime": int(st.st_mtime) if st else None,
            "labels_sha256": digest}


def _quaternions_to_rotations(keys, quats: np.ndarray, source: str, skip_invalid: bool):
    """Validate (N, 4) scalar-first quaternions; return rotations and the kept mask."""
    bad_shape = quats.ndim != 2 or quats.shape[1] != 4
    if bad_shape:
        raise ValueError(f"{source}: quaternions must have 4 entries (w, x, y, z), got shape {quats.shape}.")
    norm = np.linalg.norm(quats, axis=1)
    invalid = ~np.isfinite(quats).all(1) | (np.abs(norm - 1) > 1e-3)
    if invalid.any() and not skip_invalid:
        k = keys[int(np.argmax(invalid))]
        raise ValueError(
            f"{source}: quaternion of {k!r} is non-finite or not unit (|q| = {norm[np.argmax(invalid)]:.4g}); "
            f"{int(invalid.sum())} such entries. Pass skip_invalid=True to drop them (they are counted)."
        )
    keep = ~invalid
    rots = so3.quaternion_to_matrix(torch.from_numpy(quats[keep])).float().numpy() if keep.any() else np.zeros((0, 3, 3), np.float32)
    return rots, keep


@dataclass
class SplitIndex:
    """What every source of a split lists, one entry per image: ``keys`` (``chair_0901.v003``),
    ``cad_ids`` (``None`` where a source has none: image2sphere's npz), ``classes`` (class
    names) and ``rots`` (N, 3, 3) float32 as stored. Built from the LMDB release by
    :meth:`from_lmdb`, saved by :func:`prepare` into the cache and read back by
    :meth:`from_cache`; :meth:`from_npz` reads image2sphere's conversion."""

    keys: list
    cad_ids: list
    classes: list
    rots: np.ndarray
    skipped: int = 0

    @classmethod
    def from_lmdb(cls, src: str, skip_invalid: bool = False) -> "SplitIndex":
        table = read_quaternions(os.path.join(src, "viewID2quat.pkl"))
        if not table:
            raise ValueError(f"{src}: viewID2quat.pkl lists no image; the split is empty.")
        stored = LmdbReader(src).keys()
        unlabelled = sorted(stored - set(table))
        if unlabelled:
            raise ValueError(f"{src}: {len(unlabelled)} image(s) have no quaternion in viewID2quat.pkl (first: "
                             f"{unlabelled[0]!r}); the LMDB and its labels disagree.")
        keys = sorted(table)
        quats = np.stack([table[k] for k in keys]) if keys else np.zeros((0, 4))
        rots, keep = _quaternions_to_rotations(keys, quats, src, skip_invalid)
        keys = [k for k, ok in zip(keys, keep) if ok]
        parsed = [parse_key(k) for k in keys]
        return cls(keys, [c for c, _ in parsed], [n for _, n in parsed], rots.astype(np.float32), int((~keep).sum()))

    @classmethod
    def from_cache(cls, cache: str) -> "SplitIndex":
        index = np.load(os.path.join(cache, "index.npz"))
        return cls([str(k) for k in index["keys"]], [str(c) for c in index["cad_ids"]], [str(c) for c in index["classes"]],
                   index["rots"].astype(np.float32))

    @classmethod
    def from_npz(cls, data, path: str, class_names) -> "SplitIndex":
        rots = data["rots"].astype(np.float32)
        check_rotations(torch.from_numpy(rots), f"{path}: rots", atol=1e-3)
        cat_ids = data["cat_ids"].astype(np.int64)
        bad = (cat_ids < 0) | (cat_ids >= len(class_names))
        if bad.any():
            raise ValueError(f"{path}: cat_ids must index the {len(class_names)} classes, found {int(cat_ids[bad][0])}.")
        names = [class_names[c] for c in cat_ids]
        return cls([f"{n}_npz{i:06d}" for i, n in enumerate(names)], [None] * len(names), names, rots)

    def save(self, cache: str) -> None:
        np.savez(os.path.join(cache, "index.npz"), keys=np.array(self.keys), cad_ids=np.array(self.cad_ids),
                 classes=np.array(self.classes), rots=self.rots)


def prepare(root: str, splits=tuple(SPLITS), skip_invalid: bool = False, progress: bool = True) -> dict:
    """Convert the LMDB splits under ``root`` into the local cache; returns counts per split."""
    counts = {}
    for split in splits:
        src = lmdb_dir(root, split)
        if not os.path.isdir(src):
            continue
        index = SplitIndex.from_lmdb(src, skip_invalid)
        keys = index.keys
        db = LmdbReader(src)
        out = os.path.join(root, "cache", split)
        os.makedirs(out, exist_ok=True)
        first = decode_image(db.get(keys[0]), keys[0]) if keys else np.zeros((224, 224), np.uint8)
        images = np.lib.format.open_memmap(os.path.join(out, "images.npy.tmp"), mode="w+", dtype=np.uint8,
                                           shape=(len(keys), *first.shape))
        iterator = keys
        if progress:
            from rich.progress import track

            iterator = track(keys, description=f"prepare {split}")
        for i, key in enumerate(iterator):
            img = decode_image(db.get(key), key)
            if img.shape != first.shape:
                raise ValueError(f"{src}: image {key!r} is {img.shape}, others are {first.shape}.")
            images[i] = img
        db.close()
        images.flush()
        del images
        index.save(out)
        os.replace(os.path.join(out, "images.npy.tmp"), os.path.join(out, "images.npy"))
        meta = {"split": split, "count": len(keys), "skipped_invalid": index.skipped, "image_shape": list(first.shape),
                "source": os.path.basename(src), "source_fingerprint": lmdb_fingerprint(src)}
        with open(os.path.join(out, "meta.json"), "w") as f:
            json.dump(meta, f, indent=1)
        counts[split] = meta
    if not counts:
        raise FileNotFoundError(f"no ModelNet10-SO(3) LMDB folder (*.Rawjpg.lmdb) under {root}.")
    return counts


class ModelNet10SO3(Dataset):
    """ModelNet10-SO(3) images with their rotations.

    Parameters
    ----------
    root : str
        Folder of the release (or of a rendered set in the same layout).
    split : {"train", "train_20V", "test"}
        ``train`` = 100 views per CAD model, ``train_20V`` = 20, ``test`` = 20.
    image_size : int, optional
        Output size (default: as stored, 224).
    views_per_model : int, optional
        Few-shot: the first k views (by view number) of every CAD model, k ≤ views stored.
    classes : sequence of str, optional
        Restrict to these classes (indices stay those of ``class_names``).
    normalize : {"none", "imagenet"}
    channels : {1, 3}
        Grayscale is returned as 1 channel unless 3 are asked (or ImageNet normalisation).
    source : {"auto", "cache", "lmdb", "npz"}
    class_names : sequence of str or "auto", optional
        The class list (default ModelNet10's); ``"auto"`` takes the sorted class names found in
        the keys (rendered folders of arbitrary meshes).
    skip_invalid : bool
        Drop entries with invalid quaternions (counted in ``self.skipped``) instead of failing.
    label_frame : {"object_to_camera", "camera_to_object"}
        What the stored rotations mean; items are always object-to-camera
        (:mod:`equipose.data.label_frame`).

    Items
    -----
    ``{"img": (C, H, W) float, "rot": (3, 3) float object-to-camera, "cls": int, "cad_id": str,
    "key": str (e.g. ``chair_0901.v003``), "index": int}``.
    """

    def __init__(self, root: str, split: str = "train", image_size: int | None = None, views_per_model: int | None = None,
                 classes=None, normalize: str = "none", channels: int | None = None, source: str = "auto",
                 class_names=None, skip_invalid: bool = False, label_frame: str = "object_to_camera"):
        if not os.path.isdir(root):
            raise FileNotFoundError(f"ModelNet10-SO(3) root {root} does not exist; render one with "
                                    f"`python -m equipose.render modelnet10-synth --out {root}` or point to the release.")
        lmdb_dir(root, split)  # validates the split
        self.root, self.split = root, split
        self.label_frame = check_label_frame(label_frame)
        self.class_names = CLASSES if class_names is None else class_names
        self.image_size, self.normalize, self.channels = image_size, normalize, channels
        self.skipped = 0
        self._images = self._lmdb = None
        self.source = self._resolve_source(source)
        if self.source == "cache":
            cache = os.path.join(root, "cache", split)
            self._check_cache_fresh(cache)
            index = SplitIndex.from_cache(cache)
            self._images = np.load(os.path.join(cache, "images.npy"), mmap_mode="r")
            if len(self._images) != len(index.keys):
                raise ValueError(f"{cache} is inconsistent ({len(self._images)} images, {len(index.keys)} keys); rerun `{PREPARE}`.")
            where = cache
        elif self.source == "lmdb":
            where = lmdb_dir(root, split)
            index = SplitIndex.from_lmdb(where, skip_invalid)
            self._lmdb = LmdbReader(where)
        else:
            where = os.path.join(root, NPZ_FILES[split])
            data = np.load(where)
            missing = {"imgs", "rots", "cat_ids"} - set(data.files)
            if missing:
                raise ValueError(f"{where} lacks the keys {sorted(missing)} (image2sphere's npz has imgs, rots, cat_ids).")
            if self.class_names == "auto":
                self.class_names = CLASSES
            index = SplitIndex.from_npz(data, where, self.class_names)
            imgs = data["imgs"]
            self._images = imgs[..., 0] if imgs.ndim == 4 else imgs
        self.skipped = index.skipped
        self.keys, self.cad_ids, self.rots = index.keys, index.cad_ids, index.rots
        self.cat_ids = self._class_ids(index.classes, where)
        self.rots = to_object_to_camera(self.rots, self.label_frame).astype(np.float32)
        self.indices = np.arange(len(self.keys))
        if classes is not None:
            unknown = sorted(set(classes) - set(self.class_names))
            if unknown:
                raise ValueError(f"`classes` contains unknown names {unknown}; the dataset has {tuple(self.class_names)}.")
            wanted = np.array([self.class_names.index(c) for c in classes])
            self.indices = self.indices[np.isin(self.cat_ids[self.indices], wanted)]
        if views_per_model is not None:
            self.indices = self._few_shot(views_per_model)

    def _check_cache_fresh(self, cache: str) -> None:
        """Refuse a prepared cache whose LMDB changed since ``prepare`` (labels or images)."""
        src = lmdb_dir(self.root, self.split)
        if not os.path.isdir(src):
            return  # the cache alone (the LMDB was removed after preparing): nothing to compare
        with open(os.path.join(cache, "meta.json")) as f:
            recorded = json.load(f).get("source_fingerprint")
        if recorded != lmdb_fingerprint(src):
            raise ValueError(f"{cache} is stale: {src} changed since it was prepared (labels or images). Rebuild it with "
                             f"`{PREPARE.replace('<root>', self.root)}`, or read the LMDB with source=lmdb.")

    def _class_ids(self, names: list[str], source: str) -> np.ndarray:
        if self.class_names == "auto":
            self.class_names = tuple(sorted(set(names)))
        unknown = sorted(set(names) - set(self.class_names))
        if unknown:
            raise ValueError(f"{source}: unknown classes {unknown}; expected {tuple(self.class_names)} "
                             f"(pass class_names='auto' for a rendered folder of other meshes).")
        lookup = {c: i for i, c in enumerate(self.class_names)}
        return np.array([lookup[c] for c in names], dtype=np.int64)

    def _resolve_source(self, source: str) -> str:
        sources = ("auto", "cache", "lmdb", "npz")
        if source not in sources:
            raise ValueError(f"`source` must be one of {sources}, got {source!r}.")
        has = {
            "cache": os.path.isfile(os.path.join(self.root, "cache", self.split, "images.npy")),
            "lmdb": os.path.isdir(lmdb_dir(self.root, self.split)),
            "npz": os.path.isfile(os.path.join(self.root, NPZ_FILES[self.split])),
        }
        if source != "auto":
            if not has[source]:
                hint = f" Build it with `{PREPARE}`." if source == "cache" else ""
                raise FileNotFoundError(f"no {source} data for split {self.split!r} under {self.root}.{hint}")
            return source
        for name in ("cache", "lmdb", "npz"):
            if has[name]:
                return name
        raise FileNotFoundError(
            f"no ModelNet10-SO(3) split {self.split!r} under {self.root}: expected {os.path.basename(lmdb_dir(self.root, self.split))}/, "
            f"cache/{self.split}/ (made by `{PREPARE}`) or {NPZ_FILES[self.split]}."
        )

    def _few_shot(self, k: int) -> np.ndarray:
        if self.cad_ids and self.cad_ids[0] is None:
            raise ValueError("few-shot subsets need CAD ids, which image2sphere's npz files do not have; use the LMDB or cache.")
        if not isinstance(k, int) or k < 1:
            raise ValueError(f"`views_per_model` must be a positive integer, got {k!r}.")
        by_cad: dict[str, list[int]] = {}
        for i in self.indices:
            by_cad.setdefault(self.cad_ids[i], []).append(int(i))
        most = max((len(v) for v in by_cad.values()), default=0)
        if k > most:
            raise ValueError(f"`views_per_model`={k} exceeds the {most} views per CAD model of split {self.split!r}.")
        chosen = []
        for cad in sorted(by_cad):
            views = sorted(by_cad[cad], key=lambda i: self.keys[i])
            chosen.extend(views[:k])
        return np.array(sorted(chosen), dtype=np.int64)

    def __len__(self) -> int:
        return len(self.indices)

    def key(self, i: int) -> str:
        """Item key of item i (``chair_0901.v003``), as stored in the release."""
        return self.keys[int(self.indices[i])]

    def load_into_memory(self) -> "ModelNet10SO3":
        """Decode every selected item once into one uint8 array held by the dataset (≈ H·W bytes
        an image: 41 MB for 10 000 images at 64²), so that items are read without LMDB or JPEG
        work and without worker processes. The items are those of the LMDB or cache, bit for bit.
        Returns the dataset."""
        if self._images is not None and not isinstance(self._images, np.memmap):
            return self  # npz images, or already in memory
        first = self.image(0) if len(self) else np.zeros((0, 0), np.uint8)
        images = np.zeros((len(self.keys), *first.shape), dtype=np.uint8)
        for i in range(len(self)):
            image = self.image(i)
            if image.shape != first.shape:
                raise ValueError(f"{self.root}: item {self.key(i)} is {image.shape[1]}×{image.shape[0]}, the split's first "
                                 f"{first.shape[1]}×{first.shape[0]}; a split of mixed sizes cannot be held in memory "
                                 f"(set dataset.datamodule.in_memory=false).")
            images[int(self.indices[i])] = image
        if self._lmdb is not None:
            self._lmdb.close()  # the environment closes with its last reader
        self._images, self._lmdb = images, None
        return self

    def image(self, i: int) -> np.ndarray:
        """uint8 (H, W) image of item i."""
        j = int(self.indices[i])
        if self._images is not None:
            return np.array(self._images[j])  # a private copy of the memory-mapped row
        return decode_image(self._lmdb.get(self.keys[j]), self.keys[j])

    def __getitem__(self, i: int) -> dict:
        j = int(self.indices[i])
        return {
            "img": to_tensor(self.image(i), self.image_size, self.normalize, self.channels),
            "rot": torch.from_numpy(self.rots[j]),
            "cls": int(self.cat_ids[j]),
            "cad_id": self.cad_ids[j] or "",
            "key": self.keys[j],
            "index": i,
        }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m equipose.data.modelnet", description="ModelNet10-SO(3) tools")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("prepare", help="convert the LMDB splits under ROOT into the local cache")
    p.add_argument("root")
    p.add_argument("--skip-invalid", action="store_true", help="drop (and count) entries with invalid quaternions")
    args = parser.parse_args(argv)
    counts = prepare(args.root, skip_invalid=args.skip_invalid)
    for split, meta in counts.items():
        print(f"{split}: {meta['count']} images {tuple(meta['image_shape'])} from {meta['source']} "
              f"(skipped invalid: {meta['skipped_invalid']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
