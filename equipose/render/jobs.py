"""Render jobs: ``modelnet10-synth``, ``meshes`` and ``symsol``, deterministic by seed."""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import os
import shutil
import tempfile

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from .renderer import Renderer
from .shapes import MODEL_VERSIONS, SYNTH_CLASSES, make_model
from .solids import make_solid
from .symmetry import mesh_symmetries
from .writers import ModelNetLmdbWriter, write_symsol_split

__all__ = ["render_modelnet10_synth", "render_meshes", "render_symsol", "MANIFEST", "modelnet10_synth_settings", "meshes_settings",
           "read_manifest", "MANIFEST_DEFAULTS", "symsol_settings",
           "manifest_differences", "MANIFEST_LOCATION_KEYS"]

MANIFEST = "render.json"  # what a modelnet10-synth folder was rendered with
# Settings a modelnet10-synth render.json written before they existed lacks, with the value it
# was rendered with. Kept: it protects a published result — the tables of results/ were measured on
# modelnet10_synth_64 folders rendered before models_version was recorded (version 1), and this lets
# `make reproduce` run on that same folder instead of refusing it.
MANIFEST_DEFAULTS = {"models_version": 1}
# Keys of a render.json that say where its inputs were read (a meshes job's ``folder``, an absolute
# path), not what was rendered: the same meshes rendered from another checkout are the same data
# (equipose.platform.provenance.data_fingerprint leaves them out)
MANIFEST_LOCATION_KEYS = ("folder",)


def read_manifest(root: str) -> dict | None:
    """The ``render.json`` record of a rendered folder, or ``None`` when it has none."""
    path = os.path.join(root, MANIFEST)
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        record = json.load(f)
    # a modelnet10-synth record (the other jobs name theirs) written before a setting existed
    return record if "job" in record else {**MANIFEST_DEFAULTS, **record}


def manifest_differences(found: dict, wanted: dict) -> dict:
    """``{setting: (on disk, asked)}`` for every setting of ``wanted`` that the ``render.json``
    record ``found`` (:func:`read_manifest`) holds otherwise; empty when the folder has what is asked."""
    return {k: (found.get(k), v) for k, v in wanted.items() if found.get(k) != v}


@contextlib.contextmanager
def staged_folder(out: str):
    """Render into a temporary sibling of ``out`` and rename it to ``out`` once complete, so that
    an interrupted render leaves no half-written dataset behind (only a ``.<name>.partial-*``
    sibling, removed when the failure is an exception). A folder that already holds files is
    refused — a rendered one (it has a ``render.json``) and, above all, someone's own data."""
    out = os.path.abspath(out)
    if os.path.isdir(out) and os.listdir(out):
        if read_manifest(out) is None:
            raise FileExistsError(f"{out} already holds files and no {MANIFEST}: it is not a folder rendered by equipose "
                                  f"(a release or your own data?), so nothing is written into it. Render into another "
                                  f"folder (--out, or dataset.datamodule.root=...), or empty it first.")
        raise FileExistsError(f"{out} is already a rendered folder ({os.path.join(out, MANIFEST)}); delete it to re-render.")
    parent = os.path.dirname(out)
    os.makedirs(parent, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=f".{os.path.basename(out)}.partial-", dir=parent)
    try:
        yield tmp
        if os.path.isdir(out):
            os.rmdir(out)  # empty (checked above)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _write_manifest(folder: str, settings: dict) -> None:
    with open(os.path.join(folder, MANIFEST), "w") as f:
        json.dump(settings, f, indent=1)


def modelnet10_synth_settings(**kwargs) -> dict:
    """The settings that determine a ``modelnet10-synth`` folder's content: ``kwargs`` of
    :func:`render_modelnet10_synth` over its defaults (the backend and progress bar excluded —
    both backends render the same images)."""
    params = inspect.signature(render_modelnet10_synth).parameters
    unknown = sorted(set(kwargs) - set(params) - {"out"})
    if unknown:
        raise TypeError(f"unknown modelnet10-synth render option(s) {unknown}; known: {sorted(set(params) - {'out'})}.")
    settings = {k: p.default for k, p in params.items() if k not in ("out", "backend", "progress")}
    settings.update({k: v for k, v in kwargs.items() if k in settings})
    settings["classes"] = list(settings["classes"])
    return settings


def _progress(total: int, description: str, enabled: bool):
    from rich.progress import Progress

    progress = Progress(disable=not enabled, transient=False)
    task = progress.add_task(description, total=total)
    return progress, task


def _gray(img: np.ndarray) -> np.ndarray:
    return img[..., 0]  # white meshes: the three channels are equal


def _render_split(renderer, models, views, seed, writer, progress, task):
    """Render ``views`` uniformly random rotations of every (key prefix, mesh) into ``writer``."""
    for m, (cad, mesh) in enumerate(models):
        rots = Rotation.random(views, random_state=np.random.default_rng([seed, m]))
        images = renderer.render_views(mesh.vertices, mesh.faces, rots.as_matrix())
        quats = rots.as_quat(scalar_first=True)
        for v in range(views):
            writer.add(f"{cad}.v{v + 1:03d}", _gray(images[v]), quats[v])
        progress.advance(task, views)


def render_modelnet10_synth(out: str, models_per_class: int = 20, test_models_per_class: int = 5,
                            train_views: int = 100, test_views: int = 20, image_size: int = 224, seed: int = 0,
                            classes=SYNTH_CLASSES, models_version: int = 1, backend: str = "auto",
                            progress: bool = True) -> dict:
    """Procedural ModelNet10 models rendered in the official ModelNet10-SO(3) layout.

    Writes ``train_100V.Rawjpg.lmdb`` (``train_views`` per training model; the name is kept
    whatever the count, so the loader reads it unchanged), ``train_20V.Rawjpg.lmdb`` (the first
    ``min(20, train_views)`` views of the same models, as the release) and
    ``test_20V.Rawjpg.lmdb`` (other models), every mesh as ``meshes/<class>/<cad>.off``, and
    the settings as ``render.json`` (:data:`MANIFEST`) with ``test_symmetries``: the number of
    rotations that map each test model onto itself (:func:`~equipose.render.symmetry.mesh_symmetries`;
    1 = no rotational symmetry). ``models_version`` picks the version of the procedural models
    (:data:`~equipose.render.shapes.MODEL_VERSIONS`; :mod:`equipose.render.shapes` says what each is).
    """
    if models_version not in MODEL_VERSIONS:
        raise ValueError(f"models_version must be one of {MODEL_VERSIONS} (the versions of the modelnet10-synth models), "
                         f"got {models_version!r}.")
    renderer = Renderer(image_size, backend)
    with staged_folder(out) as tmp:
        counts = _render_modelnet10_synth_into(tmp, renderer, models_per_class, test_models_per_class, train_views,
                                               test_views, image_size, seed, classes, models_version, progress)
    return {"backend": renderer.backend, "counts": counts, "fallback_reason": renderer.fallback_reason}


def _render_modelnet10_synth_into(out, renderer, models_per_class, test_models_per_class, train_views, test_views,
                                  image_size, seed, classes, models_version, progress) -> dict:
    splits = {"train": [], "test": []}
    for cls in classes:
        for i in range(models_per_class + test_models_per_class):
            mesh = make_model(cls, seed * 100_003 + i, models_version)
            cad = f"{cls}_{i + 1:04d}"
            folder = os.path.join(out, "meshes", cls)
            os.makedirs(folder, exist_ok=True)
            mesh.export(os.path.join(folder, f"{cad}.off"))
            splits["train" if i < models_per_class else "test"].append((cad, mesh))
    counts = {}
    total = len(splits["train"]) * train_views + len(splits["test"]) * test_views
    bar, task = _progress(total, f"modelnet10-synth ({renderer.backend})", progress)
    with bar:
        for name, models, views, s in (("train_100V", splits["train"], train_views, seed),
                                       ("test_20V", splits["test"], test_views, seed + 1)):
            writer = ModelNetLmdbWriter(out, name)
            _render_split(renderer, models, views, s, writer, bar, task)
            counts[name] = writer.close()
    _subset_train_20v(out, min(20, train_views))
    counts["train_20V"] = len(splits["train"]) * min(20, train_views)
    settings = modelnet10_synth_settings(models_per_class=models_per_class, test_models_per_class=test_models_per_class,
                                         train_views=train_views, test_views=test_views, image_size=image_size,
                                         seed=seed, classes=classes, models_version=models_version)
    # rotational symmetries of each test model (mesh_symmetries; 1 = none but the identity)
    settings["test_symmetries"] = {cad: len(mesh_symmetries(mesh.vertices, mesh.faces)) for cad, mesh in splits["test"]}
    _write_manifest(out, settings)
    return counts


def _subset_train_20v(out: str, views: int) -> None:
    """``train_20V`` = the first ``views`` views of every training model (copied, not re-rendered)."""
    import pickle

    from equipose.data import LmdbReader

    src = os.path.join(out, "train_100V.Rawjpg.lmdb")
    with open(os.path.join(src, "viewID2quat.pkl"), "rb") as f:
        quats = pickle.load(f, encoding="latin1")
    keep = {k: q for k, q in quats.items() if int(k.rsplit(".v", 1)[1]) <= views}
    writer = ModelNetLmdbWriter(out, "train_20V")
    reader = LmdbReader(src)
    for k, q in keep.items():
        writer.add_encoded(k, reader.get(k), q)
    reader.close()
    writer.close()


def _mesh_files(folder: str) -> list[str]:
    files = sorted(f for f in os.listdir(folder) if f.lower().endswith((".obj", ".off", ".stl")))
    if not files:
        raise FileNotFoundError(f"no .obj/.off/.stl meshes in {folder}.")
    return files


def meshes_settings(folder: str, train_views: int = 100, test_views: int = 20, image_size: int = 224, seed: int = 0) -> dict:
    """The settings that determine a meshes render's content: the mesh files (their names and a
    SHA-256 of their bytes, ``content``: the same meshes wherever their folder is), the views,
    the image size and the seed. The folder's path is recorded beside them, not compared."""
    files = _mesh_files(folder)
    digest = hashlib.sha256()
    for f in files:
        with open(os.path.join(folder, f), "rb") as fh:
            digest.update(f.encode() + b"\0" + hashlib.sha256(fh.read()).digest())
    return {"job": "meshes", "files": files, "content": digest.hexdigest()[:16], "train_views": train_views,
            "test_views": test_views, "image_size": image_size, "seed": seed}


def render_meshes(folder: str, out: str, train_views: int = 100, test_views: int = 20, image_size: int = 224,
                  seed: int = 0, backend: str = "auto", progress: bool = True) -> dict:
    """Render every ``.obj/.off/.stl`` file of ``folder`` into the ModelNet10-SO(3) layout,
    class = file name (keys ``<name>_0001.vNNN``); train and test views are different random
    rotations of the same mesh. ``render.json`` records :func:`meshes_settings` and the folder."""
    files = _mesh_files(folder)
    settings = meshes_settings(folder, train_views, test_views, image_size, seed)
    renderer = Renderer(image_size, backend)
    models = []
    for f in files:
        mesh = trimesh.load(os.path.join(folder, f), force="mesh", process=False)
        if len(mesh.faces) == 0:
            raise ValueError(f"{os.path.join(folder, f)} has no faces.")
        models.append((f"{os.path.splitext(f)[0].replace('.', '_')}_0001", mesh))
    bar, task = _progress(len(models) * (train_views + test_views), f"meshes ({renderer.backend})", progress)
    counts = {}
    with bar, staged_folder(out) as tmp:
        for name, views, s in (("train_100V", train_views, seed), ("test_20V", test_views, seed + 1)):
            writer = ModelNetLmdbWriter(tmp, name)
            _render_split(renderer, models, views, s, writer, bar, task)
            counts[name] = writer.close()
        _write_manifest(tmp, {**settings, "folder": os.path.abspath(folder)})
    return {"backend": renderer.backend, "counts": counts, "classes": [m[0].rsplit("_", 1)[0] for m in models]}


def symsol_settings(shapes=("tet", "cube", "icosa", "cone", "cyl"), train_views: int = 1000, test_views: int = 100,
                    image_size: int = 224, seed: int = 0) -> dict:
    """The ``render.json`` record of a SYMSOL folder rendered with these settings."""
    return {"job": "symsol", "shapes": list(shapes), "train_views": train_views, "test_views": test_views,
            "image_size": image_size, "seed": seed}


def render_symsol(out: str, shapes=("tet", "cube", "icosa", "cone", "cyl"), train_views: int = 1000,
                  test_views: int = 100, image_size: int = 224, seed: int = 0, backend: str = "auto",
                  progress: bool = True) -> dict:
    """SYMSOL shapes in the raw layout, with the full set of equivalent rotations per image."""
    renderer = Renderer(image_size, backend, background=0.0)
    bar, task = _progress(len(shapes) * (train_views + test_views), f"symsol ({renderer.backend})", progress)
    with bar, staged_folder(out) as tmp:
        _write_manifest(tmp, symsol_settings(shapes, train_views, test_views, image_size, seed))
        for split, views, s in (("train", train_views, seed), ("test", test_views, seed + 1)):
            images, rotations = {}, {}
            for k, name in enumerate(shapes):
                v, f, colors, group = make_solid(name)
                rots = Rotation.random(views, random_state=np.random.default_rng([s, k])).as_matrix()
                images[name] = list(renderer.render_views(v, f, rots, colors))
                rotations[name] = rots[:, None] @ group[None]  # (N, |G|, 3, 3): R S
                bar.advance(task, views)
            write_symsol_split(tmp, split, images, rotations)
    return {"backend": renderer.backend, "shapes": list(shapes)}
