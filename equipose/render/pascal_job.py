"""The ``pascal3d-synth`` render job: a PASCAL3D+ release 1.1 stand-in, and RenderForCNN's layout.

Procedural models of the twelve classes (:mod:`equipose.render.pascal_shapes`) are rendered in
colour through the release's camera (:mod:`equipose.render.pascal_camera`, ``project_3d``) over
procedural clutter (:mod:`equipose.render.backgrounds`) and written as the release writes them
(the layout is :mod:`equipose.data.pascal3d`'s docstring):

- ``Images/<cls>_pascal/<id>.jpg`` and ``Images/<cls>_imagenet/<id>.JPEG`` — one object per image,
  off-centre in a larger image, a tenth of them truncated by the border and a tenth occluded by a
  foreground block, small ones flagged ``difficult`` (the loader's default skips all three and
  counts them);
- ``Annotations/<cls>_{pascal,imagenet}/<id>.mat`` — the ``record`` struct
  (:func:`~equipose.render.writers.write_pascal3d_record`);
- ``PASCAL/VOCdevkit/VOC2012/ImageSets/Main/<cls>_{train,val}.txt`` and
  ``Image_sets/<cls>_imagenet_{train,val}.txt``;
- with ``synthetic_out``: ``<synset>/<model>/<synset>_<model>_a<az>_e<el>_t<theta>_d<dist>.png``,
  RenderForCNN's ``syn_images_cropped_bkg_overlaid``: other models, centred, cropped to the
  object and overlaid on clutter.

Viewpoints follow the release's distribution: azimuth uniform over the circle, elevation mostly
near the horizon (a normal of mean 8° and deviation 10°, one in ten drawn from 10–60°), in-plane
θ small (deviation 4°). ``viewport`` is 800 where the release has 2000: the images are about 2.5×
smaller, and the ratio of camera distance to object size stays the release's. Each folder gets a
``render.json`` (:data:`~equipose.render.jobs.MANIFEST`) with its settings; a folder that holds
files and no ``render.json`` (the real release) is never written into.
"""

from __future__ import annotations

import hashlib
import inspect
import os

import numpy as np
from PIL import Image

from .backgrounds import background, composite
from .jobs import _progress, _write_manifest, staged_folder
from .pascal_camera import cad_to_camera, camera_to_pixels
from .pascal_shapes import PASCAL_SYMMETRIES, PASCAL_SYNTH_CLASSES, make_pascal_model
from .perspective import PerspectiveRenderer
from .writers import write_pascal3d_image_sets, write_pascal3d_record

__all__ = ["render_pascal3d_synth", "pascal3d_synth_settings", "render_annotated_image", "write_annotated_image",
           "render_synthetic_image", "SYNSETS", "IMAGE_SIZES", "VIEWPORT"]

# ShapeNet / WordNet synsets of the classes (RenderForCNN's folder names, ImageNet's wnids)
SYNSETS = {"aeroplane": "02691156", "bicycle": "02834778", "boat": "02858304", "bottle": "02876657", "bus": "02924116",
           "car": "02958343", "chair": "03001627", "diningtable": "04379243", "motorbike": "03790512", "sofa": "04256520",
           "train": "04468005", "tvmonitor": "03211117"}
IMAGE_SIZES = ((200, 150), (240, 180), (180, 180), (150, 200))  # (width, height), drawn per image
VIEWPORT, FOCAL = 800.0, 1.0
_SYNTHETIC_CANVAS, _SYNTHETIC_FOCAL, _SYNTHETIC_DISTANCE = 128, 150.0, 3


def pascal3d_synth_settings(**kwargs) -> dict:
    """The ``render.json`` record of a ``pascal3d-synth`` release folder: ``kwargs`` of
    :func:`render_pascal3d_synth` over its defaults (the output folders, backend and progress
    bar excluded: they do not change the images)."""
    params = inspect.signature(render_pascal3d_synth).parameters
    excluded = ("out", "synthetic_out", "backend", "progress")
    unknown = sorted(set(kwargs) - set(params) - set(excluded))
    if unknown:
        raise TypeError(f"unknown pascal3d-synth render option(s) {unknown}; known: {sorted(set(params) - set(excluded))}.")
    settings = {"job": "pascal3d-synth"}
    settings.update({k: p.default for k, p in params.items() if k not in excluded})
    settings.update({k: v for k, v in kwargs.items() if k not in excluded})
    settings["classes"] = list(settings["classes"])
    return settings


def _viewpoint(rng) -> tuple[float, float, float]:
    azimuth = rng.uniform(0, 360)
    elevation = rng.uniform(10, 60) if rng.random() < 0.1 else float(np.clip(rng.normal(8, 10), -20, 70))
    theta = float(np.clip(rng.normal(0, 4), -20, 20))
    return azimuth, elevation, theta


def _view_name(azimuth: float) -> str:
    return ("Frontal", "Left", "Rear", "Right")[int(((azimuth + 45) % 360) // 90)]


def render_annotated_image(renderer, model, rng):
    """One annotated image of ``model`` at a viewpoint drawn from the release's distribution.

    Returns
    -------
    image : (H, W, 3) uint8
        One of :data:`IMAGE_SIZES`, the object composited over clutter (and a foreground block
        where it is occluded).
    fields : dict or None
        The object's record fields — ``view``, ``bbox`` (x1 y1 x2 y2, 1-based inclusive, of its
        visible pixels), ``truncated``, ``occluded``, ``difficult`` and ``viewpoint`` (azimuth,
        elevation, theta in degrees, distance, focal, px, py 1-based, viewport) — or None where
        nothing of it is visible.
    """
    width, height = IMAGE_SIZES[int(rng.integers(len(IMAGE_SIZES)))]
    azimuth, elevation, theta = _viewpoint(rng)
    small = rng.random() < 0.05
    fraction = rng.uniform(0.08, 0.15) if small else rng.uniform(0.3, 0.7)  # object diameter / shorter side
    distance = 2 * VIEWPORT * FOCAL / (fraction * min(width, height))
    radius = fraction * min(width, height) / 2
    if rng.random() < 0.1:  # truncated: the origin near or past a border
        px, py = rng.choice([rng.uniform(-0.3, 0.3) * radius, width - rng.uniform(-0.3, 0.3) * radius]), rng.uniform(0, height)
        if rng.random() < 0.5:
            px, py = rng.uniform(0, width), rng.choice([rng.uniform(-0.3, 0.3) * radius, height - rng.uniform(-0.3, 0.3) * radius])
    else:
        px, py = rng.uniform(radius, width - radius), rng.uniform(radius, height - radius)
    rotation, translation = cad_to_camera(azimuth, elevation, theta, distance)
    points = model.vertices @ rotation.T + translation
    rgb, mask = renderer.render(points, model.faces, model.colors, width, height, VIEWPORT * FOCAL, px, py)
    uv = camera_to_pixels(points, FOCAL, VIEWPORT, px, py)
    truncated = bool((uv < 0).any() or (uv[:, 0] > width).any() or (uv[:, 1] > height).any())
    image = composite(rgb, mask, background(rng, width, height))
    visible, occluded = mask, False
    if mask.any() and rng.random() < 0.1:  # a foreground block over one side of the object
        rows, cols = np.nonzero(mask)
        r0, r1, c0, c1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
        block = np.zeros_like(mask)
        side, share = int(rng.integers(4)), rng.uniform(0.25, 0.5)
        if side == 0:
            block[:, c0: c0 + int((c1 - c0) * share) + 1] = True
        elif side == 1:
            block[:, c1 - int((c1 - c0) * share) - 1:] = True
        elif side == 2:
            block[r1 - int((r1 - r0) * share) - 1:, :] = True
        else:
            block[: r0 + int((r1 - r0) * share) + 1, :] = True
        block[: max(r0 - 5, 0)] = block[r1 + 5:] = False
        block[:, : max(c0 - 5, 0)] = block[:, c1 + 5:] = False
        image = np.where(block[..., None], (rng.uniform(0, 1, 3) * 255).astype(np.uint8), image)
        occluded = bool((block & mask).sum() >= 0.1 * mask.sum())
        visible = mask & ~block
    if not visible.any():
        return image, None
    rows, cols = np.nonzero(visible)
    bbox = np.array([cols.min() + 1, rows.min() + 1, cols.max() + 1, rows.max() + 1], dtype=np.float64)  # 1-based, inclusive
    difficult = bool(max(bbox[2] - bbox[0], bbox[3] - bbox[1]) + 1 < 25)  # small: what VOC annotators flag
    viewpoint = {"azimuth": azimuth, "azimuth_coarse": float(round(azimuth / 15) * 15 % 360), "elevation": elevation,
                 "elevation_coarse": float(round(elevation / 15) * 15), "theta": theta, "distance": distance,
                 "focal": FOCAL, "px": px + 0.5, "py": py + 0.5, "viewport": VIEWPORT, "error": 0.0}
    return image, {"view": _view_name(azimuth), "bbox": bbox, "truncated": int(truncated), "occluded": int(occluded),
                   "difficult": int(difficult), "viewpoint": viewpoint}


def render_synthetic_image(renderer, model, rng):
    """One RenderForCNN image: ``(RGB (h, w, 3) uint8, (azimuth, elevation, theta))`` — integer
    degrees, as its file name records them — centred on a 128² canvas at distance 3, cropped to
    the object with a small margin and overlaid on clutter."""
    azimuth, elevation, theta = _viewpoint(rng)
    azimuth, elevation, theta = int(round(azimuth)) % 360, int(round(elevation)), int(round(theta))
    n = _SYNTHETIC_CANVAS
    rotation, translation = cad_to_camera(azimuth, elevation, theta, _SYNTHETIC_DISTANCE)
    points = model.vertices @ rotation.T + translation
    rgb, mask = renderer.render(points, model.faces, model.colors, n, n, _SYNTHETIC_FOCAL, n / 2, n / 2)
    rows, cols = np.nonzero(mask)
    margin = int(rng.integers(2, 9))
    r0, r1 = max(rows.min() - margin, 0), min(rows.max() + 1 + margin, n)
    c0, c1 = max(cols.min() - margin, 0), min(cols.max() + 1 + margin, n)
    crop = composite(rgb[r0:r1, c0:c1], mask[r0:r1, c0:c1], background(rng, c1 - c0, r1 - r0))
    return crop, (azimuth, elevation, theta)


def render_pascal3d_synth(out: str, synthetic_out: str | None = None, pascal_train: int = 40, pascal_val: int = 40,
                          imagenet_train: int = 80, imagenet_val: int = 40, models_per_class: int = 8,
                          synthetic_models_per_class: int = 10, synthetic_views_per_model: int = 60, seed: int = 0,
                          classes=PASCAL_SYNTH_CLASSES, backend: str = "auto", progress: bool = True) -> dict:
    """Render the PASCAL3D+ stand-in into ``out`` (and RenderForCNN's layout into ``synthetic_out``).

    Parameters
    ----------
    out : str
        The release folder (``PASCAL3D+_release1.1``); must not exist or be empty.
    synthetic_out : str, optional
        The ``syn_images_cropped_bkg_overlaid`` folder; not rendered when ``None``.
    pascal_train, pascal_val, imagenet_train, imagenet_val : int
        Images per class of each image set (the loader's ``train`` split is PASCAL train and
        ImageNet train and val; its ``test`` split is PASCAL val).
    models_per_class : int
        Procedural models per class the annotated images show (``cad_index`` 1…N).
    synthetic_models_per_class, synthetic_views_per_model : int
        RenderForCNN models (other seeds than the annotated images') and images of each.
    seed : int
    classes : sequence of str
    backend : {"auto", "egl", "trimesh"}

    Returns
    -------
    dict
        ``backend``, ``counts`` (images per set, objects per flag) and ``fallback_reason``.
    """
    unknown = sorted(set(classes) - set(PASCAL_SYNTH_CLASSES))
    if unknown:
        raise ValueError(f"unknown PASCAL3D+ class(es) {unknown}; known: {PASCAL_SYNTH_CLASSES}.")
    settings = pascal3d_synth_settings(pascal_train=pascal_train, pascal_val=pascal_val, imagenet_train=imagenet_train,
                                       imagenet_val=imagenet_val, models_per_class=models_per_class,
                                       synthetic_models_per_class=synthetic_models_per_class,
                                       synthetic_views_per_model=synthetic_views_per_model, seed=seed, classes=classes)
    renderer = PerspectiveRenderer(backend)
    sets = {("pascal", "train"): pascal_train, ("pascal", "val"): pascal_val, ("imagenet", "train"): imagenet_train,
            ("imagenet", "val"): imagenet_val}
    total = len(classes) * (sum(sets.values()) + (synthetic_models_per_class * synthetic_views_per_model
                                                  if synthetic_out else 0))
    counts = {"images": 0, "truncated": 0, "occluded": 0, "difficult": 0, "synthetic": 0}
    bar, task = _progress(total, f"pascal3d-synth ({renderer.backend})", progress)
    with bar, staged_folder(out) as tmp:
        lists = {"pascal": {"train": {}, "val": {}}, "imagenet": {"train": {}, "val": {}}}
        for k, cls in enumerate(classes):
            models = [make_pascal_model(cls, seed * 1009 + m) for m in range(models_per_class)]
            for (source, split), n in sets.items():
                ids = lists[source][split].setdefault(cls, [])
                for i in range(n):
                    rng = np.random.default_rng([seed, k, 0 if source == "pascal" else 1, 0 if split == "train" else 1, i])
                    cad = int(rng.integers(models_per_class))
                    image, obj = render_annotated_image(renderer, models[cad], rng)
                    image_id = (f"{2008 + (k + i) % 4}_{(k * 4 + (split == 'val')) * 10_000 + i:06d}" if source == "pascal"
                                else f"n{SYNSETS[cls]}_{(split == 'val') * 100_000 + i + 1}")
                    write_annotated_image(tmp, cls, source, image_id, image, obj, cad + 1)
                    ids.append(image_id)
                    counts["images"] += 1
                    for flag in ("truncated", "occluded", "difficult"):
                        counts[flag] += int(bool(obj and obj[flag]))
                    bar.advance(task)
        write_pascal3d_image_sets(tmp, lists["pascal"], lists["imagenet"])
        _write_manifest(tmp, {**settings, "symmetries": {c: PASCAL_SYMMETRIES[c] for c in classes}, "counts": counts})
        if synthetic_out:
            counts["synthetic"] = _render_synthetic(synthetic_out, renderer, settings, bar, task)
    return {"backend": renderer.backend, "counts": counts, "fallback_reason": renderer.fallback_reason}


def write_annotated_image(root, cls, source, image_id, image, obj, cad_index):
    """``Images/<cls>_<source>/<id>.{jpg,JPEG}`` and its ``Annotations/…/<id>.mat`` record, the
    object (``obj``: :func:`render_annotated_image`'s fields; None: an image without one) of class
    ``cls`` showing CAD model ``cad_index`` (1-based)."""
    ext = "jpg" if source == "pascal" else "JPEG"
    folder = f"{cls}_{source}"
    for sub in ("Images", "Annotations"):
        os.makedirs(os.path.join(root, sub, folder), exist_ok=True)
    Image.fromarray(image).save(os.path.join(root, "Images", folder, f"{image_id}.{ext}"), format="JPEG", quality=92)
    objects = [] if obj is None else [{"class": cls, "cad_index": cad_index, **obj}]
    write_pascal3d_record(os.path.join(root, "Annotations", folder, f"{image_id}.mat"), f"{image_id}.{ext}", folder,
                          "PASCAL VOC2012" if source == "pascal" else "ImageNet", image.shape[1::-1], objects,
                          "size" if source == "pascal" else "imgsize")


def _render_synthetic(out, renderer, settings, bar, task) -> int:
    n = 0
    with staged_folder(out) as tmp:
        for k, cls in enumerate(settings["classes"]):
            for m in range(settings["synthetic_models_per_class"]):
                model = make_pascal_model(cls, 10_000_019 + settings["seed"] * 1009 + m)  # not an annotated image's model
                name = hashlib.md5(f"{cls}/{settings['seed']}/{m}".encode()).hexdigest()
                folder = os.path.join(tmp, SYNSETS[cls], name)
                os.makedirs(folder)
                for v in range(settings["synthetic_views_per_model"]):
                    rng = np.random.default_rng([settings["seed"], k, 2, m, v])
                    image, (a, e, t) = render_synthetic_image(renderer, model, rng)
                    d = _SYNTHETIC_DISTANCE
                    Image.fromarray(image).save(os.path.join(folder, f"{SYNSETS[cls]}_{name}_a{a:03d}_e{e:03d}_t{t:03d}_d{d:03d}.png"))
                    n += 1
                    bar.advance(task)
        _write_manifest(tmp, {**settings, "job": "pascal3d-synth-renderforcnn"})
    return n
