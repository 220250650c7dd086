"""PASCAL3D+ release 1.1, with the RenderForCNN synthetic images.

On disk::

    <root>/Images/{cat}_{pascal,imagenet}/<id>.{jpg,JPEG}
    <root>/Annotations/{cat}_{pascal,imagenet}/<id>.mat     MATLAB struct `record`
    <root>/PASCAL/VOCdevkit/VOC2012/ImageSets/Main/{cat}_{train,val}.txt   "<id> <1|0|-1>"
    <root>/Image_sets/{cat}_imagenet_{train,val}.txt                        "<id>"
    <synthetic_root>/{synset}/{model}/{synset}_{model}_a{az}_e{el}_t{theta}_d{dist}.png

``record.objects(i)`` has ``class``, ``bbox`` (x1 y1 x2 y2, 1-based pixels), ``truncated``,
``occluded``, ``difficult`` and ``viewpoint`` (``azimuth``, ``elevation``, ``theta`` in degrees,
``distance``, ``focal``, ``px``, ``py``, ``viewport``).

Splits: ``train`` = PASCAL train (listed with label 1) + ImageNet train and val; ``test`` =
PASCAL val. Objects of the image's category are kept unless occluded, truncated or difficult
(each skip is optional), without a viewpoint (distance 0), or with an invalid box; every skip is
counted by reason in ``self.skipped``.

Rotation convention. PASCAL3D+'s ``project_3d`` maps a CAD point X to the camera frame
``X_c = R_p (X − C)`` with ``R_p = R_x(−(π/2 − e)) R_z(−a)``, rotates the image plane by θ and
flips the image y axis. The label here is the object rotation in **equipose's camera frame**
(:mod:`equipose.render.camera`: columns +x, rows +z, camera looking along −y)::

    R = Q · R_z(θ) · R_x(−(π/2 − e)) · R_z(−a),   Q = [[1, 0, 0], [0, 0, 1], [0, −1, 0]]

(Q takes PASCAL camera axes (x right, y up, z towards the viewer) to ours). With it, a point
projects to column ``px + f·M·x/(−y)`` and row ``py + f·M·z/(−y)`` of ``R (X − C)``, which the
tests check against a transcription of ``project_3d``. A horizontal flip of the image is the
viewpoint ``(−a, e, −θ)`` (mirror-symmetric CAD models), applied with the flip.

Cropping a box whose centre is off the principal point (px, py) views the object along an
oblique ray. ``perspective_correction=True`` turns the camera so that its axis passes through
the box centre: the label becomes ``C R`` with C the smallest rotation taking the ray
``(u − px, −f·M, v − py)`` (columns, depth, rows; f = focal, M = viewport) to the optical axis
``(0, −1, 0)``. The default (off) is image2sphere's: the label is R whatever the box position.
"""

from __future__ import annotations

import math
import os
import re
from collections import Counter

import numpy as np
import scipy.io
import torch
from PIL import Image
from torch.utils.data import Dataset

from ._draws import item_rng
from .images import to_tensor

__all__ = ["Pascal3D", "PASCAL_CLASSES", "SYNSETS", "viewpoint_to_rotation", "box_centre_correction", "parse_synthetic_name"]

PASCAL_CLASSES = ("aeroplane", "bicycle", "boat", "bottle", "bus", "car", "chair", "diningtable", "motorbike", "sofa",
                  "train", "tvmonitor")
SYNSETS = {"aeroplane": "02691156", "bicycle": "02834778", "boat": "02858304", "bottle": "02876657", "bus": "02924116",
           "car": "02958343", "chair": "03001627", "diningtable": "04379243", "motorbike": "03790512", "sofa": "04256520",
           "train": "04468005", "tvmonitor": "03211117"}
_Q = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
_LAYOUT = ("Images", "Annotations", "Image_sets", os.path.join("PASCAL", "VOCdevkit", "VOC2012", "ImageSets", "Main"))
_SYN = re.compile(r"_a(-?\d+)_e(-?\d+)_t(-?\d+)_d(-?\d+)\.png$")


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def viewpoint_to_rotation(azimuth: float, elevation: float, theta: float) -> np.ndarray:
    """PASCAL3D+ viewpoint (degrees) → object rotation (3, 3) in equipose's camera frame."""
    a, e, t = (math.radians(x) for x in (azimuth, elevation, theta))
    return _Q @ _rz(t) @ _rx(-(math.pi / 2 - e)) @ _rz(-a)


def box_centre_correction(du: float, dv: float, focal_pixels: float) -> np.ndarray:
    """Smallest rotation (3, 3) taking the ray through pixel offset (du, dv) from the principal
    point, ``(du, −f, dv)`` in equipose's camera frame, to the optical axis ``(0, −1, 0)``."""
    ray = np.array([du, -focal_pixels, dv], dtype=np.float64)
    ray /= np.linalg.norm(ray)
    axis = np.cross(ray, [0.0, -1.0, 0.0])
    s, c = np.linalg.norm(axis), -ray[1]
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - c) * kx @ kx


def parse_synthetic_name(name: str) -> tuple[float, float, float]:
    """``..._a347_e027_t-01_d003.png`` → (azimuth, elevation, theta) in degrees."""
    m = _SYN.search(name)
    if m is None:
        raise ValueError(f"RenderForCNN image {name!r} does not end in _a<az>_e<el>_t<theta>_d<dist>.png.")
    return float(m.group(1)), float(m.group(2)), float(m.group(3))


def _read_ids(path: str, labelled: bool) -> list[str]:
    if not os.path.isfile(path):
        raise FileNotFoundError(f"missing image set {path} (PASCAL3D+ release 1.1 layout).")
    ids = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            parts = line.split()
            if not parts:
                continue
            if labelled:
                try:
                    flag = int(parts[1]) if len(parts) >= 2 else 0
                except ValueError:
                    raise ValueError(f"{path}, line {n}: expected '<image id> <-1|0|1>', got {line.strip()!r}.") from None
                if flag != 1:
                    continue
            ids.append(parts[0])
    return ids


def _field(obj, name, default=None):
    value = getattr(obj, name, default)
    if isinstance(value, np.ndarray) and value.size == 0:
        return default
    return value


def _image_size(record):
    """(width, height) from ``record.size`` (VOC style) or ``record.imgsize``; ``None`` if absent."""
    size = _field(record, "size")
    if size is not None and _field(size, "width") is not None:
        return float(_field(size, "width")), float(_field(size, "height"))
    flat = np.asarray(_field(record, "imgsize", []), dtype=np.float64).ravel()
    return (flat[0], flat[1]) if flat.size >= 2 else None


def _objects(record):
    objs = _field(record, "objects")
    if objs is None:
        return []
    return list(np.atleast_1d(objs))


class Pascal3D(Dataset):
    """PASCAL3D+ objects: the box crop warped to ``image_size``, with its rotation.

    Parameters
    ----------
    root : str
        PASCAL3D+ release 1.1 folder.
    split : {"train", "test"}
    classes : sequence of str, optional
        Subset of :data:`PASCAL_CLASSES`.
    image_size : int
    skip_occluded, skip_truncated, skip_difficult : bool
    augment : bool, optional
        Random horizontal flip (with the matching viewpoint) and box jitter; default on for
        ``train``.
    jitter : float
        Box jitter: each side moves by up to this fraction of the box size.
    synthetic_root : str, optional
        RenderForCNN ``syn_images_cropped_bkg_overlaid`` folder (training only).
    synthetic_ratio : float
        Fraction of synthetic items in the training set (image2sphere: 0.75).
    normalize : {"none", "imagenet"}
    perspective_correction : bool
        Turn the label to the virtual camera looking at the box centre (see the module docstring).
    seed : int
        Seeds the choice of synthetic images, and with the epoch and the item every draw of the
        augmentation (box jitter, flip; :func:`equipose.data.item_rng`): an epoch's items repeat
        to the digit, in any worker.

    Items
    -----
    ``{"img": (3, S, S), "rot": (3, 3), "cls": int, "synthetic": bool}``.
    """

    def __init__(self, root: str, split: str = "train", classes=None, image_size: int = 224,
                 skip_occluded: bool = True, skip_truncated: bool = True, skip_difficult: bool = True,
                 augment: bool | None = None, jitter: float = 0.1, synthetic_root: str | None = None,
                 synthetic_ratio: float = 0.75, normalize: str = "none", perspective_correction: bool = False,
                 seed: int = 0):
        if split not in ("train", "test"):
            raise ValueError(f"`split` must be 'train' or 'test', got {split!r}.")
        if not os.path.isdir(root):
            raise FileNotFoundError(
                f"PASCAL3D+ root {root} does not exist. Unpack PASCAL3D+_release1.1 there (Images/<cls>_{{pascal,imagenet}}/, "
                f"Annotations/<cls>_{{pascal,imagenet}}/*.mat, Image_sets/, PASCAL/VOCdevkit/VOC2012/ImageSets/Main/) or point to "
                f"it with dataset.datamodule.root=<folder> (RenderForCNN images: dataset.datamodule.synthetic_root=<folder>, "
                f"or =null to train without them). Without the release, dataset.datamodule.stand_in=true renders a stand-in "
                f"in its layout there on first use (python -m equipose.render pascal3d-synth; no download).")
        missing = [part for part in _LAYOUT if not os.path.isdir(os.path.join(root, part))]
        if missing:
            raise FileNotFoundError(f"{root} is not a PASCAL3D+ release 1.1 folder: it has no {', '.join(missing)} "
                                    f"(the layout: Images/<cls>_{{pascal,imagenet}}/, Annotations/<cls>_{{pascal,imagenet}}/, "
                                    f"Image_sets/, PASCAL/VOCdevkit/VOC2012/ImageSets/Main/). Unpack the whole release there, "
                                    f"or point dataset.datamodule.root to it.")
        classes = PASCAL_CLASSES if classes is None else tuple(classes)
        unknown = sorted(set(classes) - set(PASCAL_CLASSES))
        if unknown:
            raise ValueError(f"`classes` contains unknown names {unknown}; PASCAL3D+ has {PASCAL_CLASSES}.")
        if not 0 <= synthetic_ratio < 1:
            raise ValueError(f"`synthetic_ratio` must be in [0, 1), got {synthetic_ratio}.")
        self.root, self.split, self.image_size, self.normalize = root, split, image_size, normalize
        self.augment = (split == "train") if augment is None else augment
        self.jitter, self.seed = jitter, int(seed)
        self.perspective_correction = perspective_correction
        self.skipped: Counter = Counter()
        self.items: list[dict] = []
        skips = {"occluded": skip_occluded, "truncated": skip_truncated, "difficult": skip_difficult}
        for cls in classes:
            sources = [("pascal", _read_ids(os.path.join(root, "PASCAL", "VOCdevkit", "VOC2012", "ImageSets", "Main",
                                                       f"{cls}_{'train' if split == 'train' else 'val'}.txt"), True))]
            if split == "train":
                for part in ("train", "val"):
                    sources.append(("imagenet", _read_ids(os.path.join(root, "Image_sets", f"{cls}_imagenet_{part}.txt"), False)))
            for source, ids in sources:
                for image_id in ids:
                    self._add_image(cls, source, image_id, skips)
        self.n_real = len(self.items)
        self.synthetic: list[tuple[str, int]] = []
        if synthetic_root is not None and split == "train" and synthetic_ratio > 0:
            self._add_synthetic(synthetic_root, classes, synthetic_ratio, seed)

    def _add_image(self, cls, source, image_id, skips):
        ann = os.path.join(self.root, "Annotations", f"{cls}_{source}", f"{image_id}.mat")
        if not os.path.isfile(ann):
            raise FileNotFoundError(f"missing annotation {ann} for image {image_id!r} listed in the {cls} {source} image set.")
        try:
            record = scipy.io.loadmat(ann, squeeze_me=True, struct_as_record=False)["record"]
        except Exception as err:  # noqa: BLE001 — a truncated file fails anywhere in scipy's reader (IndexError, TypeError, ...)
            raise ValueError(f"{ann} is not a readable PASCAL3D+ annotation with a `record` struct "
                             f"({type(err).__name__}: {err}); copy it again from the release.") from err
        try:
            self._add_objects(ann, record, cls, source, image_id, skips)
        except (TypeError, ValueError, AttributeError, IndexError) as err:
            raise ValueError(f"{ann}: a malformed record ({type(err).__name__}: {err}); its objects need a numeric bbox "
                             f"[x1 y1 x2 y2] and a viewpoint struct (copy the file again from the release).") from err

    def _add_objects(self, ann, record, cls, source, image_id, skips):
        folder = os.path.join(self.root, "Images", f"{cls}_{source}")
        name = str(_field(record, "filename", f"{image_id}.jpg"))
        for k, obj in enumerate(_objects(record)):
            if str(_field(obj, "class", "")) != cls:
                continue
            reason = next((r for r, on in skips.items() if on and bool(_field(obj, r, 0))), None)
            vp = _field(obj, "viewpoint")
            if reason is None and (vp is None or float(_field(vp, "distance", 0) or 0) == 0):
                reason = "no viewpoint"
            bbox = np.asarray(_field(obj, "bbox", []), dtype=np.float64).ravel()
            if reason is None and (bbox.size != 4 or not np.isfinite(bbox).all() or bbox[2] <= bbox[0] or bbox[3] <= bbox[1]):
                reason = "invalid box"
            if reason is not None:
                self.skipped[reason] += 1
                continue
            az = float(_field(vp, "azimuth", _field(vp, "azimuth_coarse", 0.0)))
            el = float(_field(vp, "elevation", _field(vp, "elevation_coarse", 0.0)))
            th = float(_field(vp, "theta", 0.0))
            if not np.isfinite([az, el, th]).all():
                self.skipped["non-finite viewpoint"] += 1
                continue
            size = _image_size(record)
            if size is not None and (bbox[2] <= 1 or bbox[3] <= 1 or bbox[0] >= size[0] or bbox[1] >= size[1]):
                self.skipped["box outside the image"] += 1  # MATLAB 1-based pixel coordinates
                continue
            camera = tuple(float(_field(vp, n, 0.0) or 0.0) for n in ("px", "py", "focal", "viewport"))
            self.items.append({"path": os.path.join(folder, name), "bbox": bbox, "viewpoint": (az, el, th),
                               "camera": camera, "cls": PASCAL_CLASSES.index(cls), "key": f"{cls}_{source}/{image_id}#{k}"})

    def _add_synthetic(self, root, classes, ratio, seed):
        pool = []
        for cls in classes:
            folder = os.path.join(root, SYNSETS[cls])
            if not os.path.isdir(folder):
                raise FileNotFoundError(f"missing RenderForCNN folder {folder} for class {cls!r} (synset {SYNSETS[cls]}).")
            for dirpath, _, files in os.walk(folder):
                pool.extend((os.path.join(dirpath, f), PASCAL_CLASSES.index(cls)) for f in sorted(files) if f.endswith(".png"))
        pool.sort()
        wanted = int(round(self.n_real * ratio / (1 - ratio)))
        order = np.random.default_rng(seed).permutation(len(pool))[: min(wanted, len(pool))]
        self.synthetic = [pool[i] for i in sorted(order)]

    def __len__(self) -> int:
        return self.n_real + len(self.synthetic)

    def key(self, i: int) -> str:
        """Item key: ``<cls>_<source>/<image id>#<object>`` for annotated objects, the file name
        for RenderForCNN images."""
        return os.path.basename(self.synthetic[i - self.n_real][0]) if i >= self.n_real else self.items[i]["key"]

    def __getitem__(self, i: int) -> dict:
        """Item ``i`` (an ``int``, or an :class:`~equipose.data.EpochIndex` that carries the epoch
        its augmentation is drawn for)."""
        rng = item_rng(self.seed, i) if self.augment else None
        i = int(i)
        if i >= self.n_real:
            path, cls = self.synthetic[i - self.n_real]
            az, el, th = parse_synthetic_name(os.path.basename(path))
            img = self._open(path)
            flip = bool(rng is not None and rng.random() < 0.5)
        else:
            item = self.items[i]
            az, el, th = item["viewpoint"]
            cls = item["cls"]
            img = self._open(item["path"])
            box = item["bbox"] - np.array([1.0, 1.0, 0.0, 0.0])  # MATLAB 1-based → pixel edges
            if rng is not None and self.jitter > 0:
                w, h = box[2] - box[0], box[3] - box[1]
                box = box + rng.uniform(-self.jitter, self.jitter, 4) * np.array([w, h, w, h])
            img = img.crop(tuple(box))
            flip = bool(rng is not None and rng.random() < 0.5)
        img = img.resize((self.image_size, self.image_size), Image.BILINEAR)
        if flip:
            img = img.transpose(Image.FLIP_LEFT_RIGHT)
            az, th = -az, -th
        rot = viewpoint_to_rotation(az, el, th)
        if self.perspective_correction and i < self.n_real:
            px, py, focal, viewport = self.items[i]["camera"]
            box = self.items[i]["bbox"] - np.array([1.0, 1.0, 0.0, 0.0])
            du, dv = (box[0] + box[2]) / 2 - px, (box[1] + box[3]) / 2 - py
            rot = box_centre_correction(-du if flip else du, dv, focal * viewport) @ rot
        return {"img": to_tensor(np.array(img), None, self.normalize, 3), "rot": torch.from_numpy(rot).float(),
                "cls": int(cls), "synthetic": i >= self.n_real, "index": i,
                "key": self.key(i)}

    @staticmethod
    def _open(path: str) -> Image.Image:
        try:
            with Image.open(path) as im:
                return im.convert("RGB")
        except FileNotFoundError:
            raise FileNotFoundError(f"missing image {path}.") from None
        except OSError as err:
            raise ValueError(f"image {path} is corrupt ({err}).") from err
