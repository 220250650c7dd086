"""Lightning DataModules for ModelNet10-SO(3) (full, few-shot, rendered), PASCAL3D+ and SYMSOL.

Each holds out a validation split from the training set — by CAD model where there is one
(ModelNet10), by annotated image for PASCAL3D+, by image for SYMSOL — deterministically by
``seed``. Datasets open their files lazily per worker process (LMDB environments, memory-mapped
caches), so workers never re-read whole files per item.
"""

from __future__ import annotations

import copy
import multiprocessing
import os

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Sampler

from equipose.data import EpochIndex, EpochSubset, ModelNet10SO3, Pascal3D, Symsol, collate_symsol
from equipose.data.label_frame import check_label_frame

__all__ = ["ModelNet10DataModule", "Pascal3DDataModule", "SymsolDataModule", "EpochSeededSampler"]


def worker_context():
    """The multiprocessing context of DataLoader workers: the platform's default start method
    (fork on Linux, spawn on macOS), named outright. Inside a job of Hydra's joblib launcher
    (``hydra/launcher=parallel``) the process-wide default is loky's, which cannot start
    DataLoader workers."""
    return multiprocessing.get_context(multiprocessing.get_all_start_methods()[0])


def render_or_check(root: str, rendered: bool, render, settings: dict, kwargs: dict) -> None:
    """Render a set into ``root`` with ``render(root, **kwargs)`` when it is not there; when it
    is, refuse a folder whose ``render.json`` records other ``settings`` than the config asks for
    (naming each setting, on disk and asked)."""
    from equipose.render.jobs import MANIFEST, manifest_differences, read_manifest

    if not rendered:
        parent = os.path.dirname(os.path.abspath(root))
        try:  # the folder the set is rendered into: writable, or one line saying so
            os.makedirs(parent, exist_ok=True)
            if not os.access(parent, os.W_OK):
                raise PermissionError(13, "Permission denied", parent)
        except OSError as err:
            raise PermissionError(f"the data set is rendered into {root} on first use, but {parent} cannot be written "
                                  f"({err.strerror or err}): set paths.data_dir (or dataset.datamodule.root) to a writable "
                                  f"folder, or render it there once with write access.") from None
        render(root, **kwargs)
        return
    found = read_manifest(root)
    if found is not None:  # a folder rendered here: it must hold what the config asks for
        diff = manifest_differences(found, settings)
        if diff:
            details = ", ".join(f"{k}: {a!r} on disk, {b!r} asked" for k, (a, b) in diff.items())
            raise ValueError(f"{root} was rendered with other settings ({details}; see {os.path.join(root, MANIFEST)}). "
                             f"Delete {root} to re-render it, or set dataset.datamodule.root to another folder.")


class EpochSeededSampler(Sampler):
    """Shuffles with a permutation that depends only on (seed, epoch): a run resumed at an epoch
    boundary sees the same order as an uninterrupted one. Lightning calls ``set_epoch``.

    Parameters
    ----------
    n : int
    seed : int
    epoch : int
        The epoch of the first permutation (a resumed run's epoch; ``set_epoch`` moves it).
    start : int
        Items of ``epoch``'s permutation already trained on (a run resumed mid-epoch): the first
        iteration over that epoch leaves them out, later ones see whole permutations.
    """

    def __init__(self, n: int, seed: int = 0, epoch: int = 0, start: int = 0):
        self.n, self.seed, self.epoch = n, seed, epoch
        self._resume = (epoch, start) if start else None

    def set_epoch(self, epoch: int) -> None:
        self.epoch = epoch

    def __iter__(self):
        """The epoch's indices, each an :class:`~equipose.data.EpochIndex` (the epoch a dataset's
        augmentation is drawn for)."""
        gen = torch.Generator().manual_seed(self.seed * 1_000_003 + self.epoch)
        order = [EpochIndex(i, self.epoch) for i in torch.randperm(self.n, generator=gen).tolist()]
        if self._resume is not None:
            epoch, start = self._resume
            self._resume = None
            if epoch == self.epoch:
                order = order[start:]
        return iter(order)

    def __len__(self) -> int:
        return self.n  # the whole epoch's: Lightning counts a resumed epoch's batches from its start


class _Base(L.LightningDataModule):
    collate_fn = None
    image_mode = "RGB"  # how the datasets decode images ("L": grayscale); stored in checkpoints for predict

    def __init__(self, batch_size: int = 64, num_workers: int = 0, val_fraction: float = 0.1, seed: int = 0,
                 in_memory: bool = False):
        super().__init__()
        if not 0 <= val_fraction < 1:
            raise ValueError(f"`val_fraction` must be in [0, 1), got {val_fraction}.")
        self.batch_size, self.num_workers, self.val_fraction, self.seed = batch_size, num_workers, val_fraction, seed
        self.in_memory = bool(in_memory)
        if self.in_memory:  # decoded once in this process: worker processes would only copy it
            self.num_workers = 0
        self.train_set = self.val_set = self.test_set = None
        self._train_position = {"epoch": 0, "start": 0}

    # The training sampler's position travels with checkpoints (Lightning saves a DataModule's
    # state_dict), so that a run resumed mid-epoch trains on the rest of that epoch's permutation
    # instead of its beginning again.
    def state_dict(self) -> dict:
        """``{"train_position": {"epoch", "start"}}``: the epoch the next training batch belongs to
        and how many items of its permutation were trained on (from the Trainer's progress)."""
        trainer = getattr(self, "trainer", None)
        if trainer is None:
            return {}
        done = trainer.fit_loop.epoch_loop.batch_progress.current.completed
        epoch = trainer.current_epoch
        total = trainer.num_training_batches
        if done >= total:  # the epoch is over: the next batch opens the next one
            epoch, done = epoch + 1, 0
        if trainer.world_size > 1:  # Lightning's DistributedSamplerWrapper shards whole permutations: a
            done = 0  # DDP run resumed mid-epoch restarts that epoch (exact at epoch boundaries only)
        return {"train_position": {"epoch": int(epoch), "start": int(done * self.batch_size)}}

    def load_state_dict(self, state: dict) -> None:
        self._train_position = dict(state.get("train_position") or {"epoch": 0, "start": 0})

    def _loader(self, dataset, shuffle: bool) -> DataLoader:
        sampler = None
        if shuffle:  # the training loader: from the restored position once, then from the start of each epoch
            sampler = EpochSeededSampler(len(dataset), self.seed, **self._train_position)
            self._train_position = {"epoch": 0, "start": 0}
        return DataLoader(dataset, batch_size=self.batch_size, sampler=sampler, num_workers=self.num_workers,
                          collate_fn=self.collate_fn, persistent_workers=self.num_workers > 0, drop_last=False,
                          multiprocessing_context=worker_context() if self.num_workers > 0 else None,
                          pin_memory=torch.cuda.is_available())  # page-locked batches copy to a GPU asynchronously

    def train_dataloader(self):
        return self._loader(self.train_set, True)

    def val_dataloader(self):
        return self._loader(self.val_set, False)

    def test_dataloader(self):
        return self._loader(self.test_set, False)

    def _split(self, dataset, groups: list) -> tuple[EpochSubset, EpochSubset]:
        """Hold out ``val_fraction`` of the distinct ``groups`` (one label per item)."""
        unique = sorted(set(groups))
        rng = np.random.default_rng(self.seed)
        n_val = int(round(len(unique) * self.val_fraction))
        val_groups = set(np.asarray(unique, dtype=object)[rng.permutation(len(unique))[:n_val]].tolist())
        val = [i for i, g in enumerate(groups) if g in val_groups]
        train = [i for i, g in enumerate(groups) if g not in val_groups]
        return EpochSubset(dataset, train), EpochSubset(dataset, val)


class ModelNet10DataModule(_Base):
    """ModelNet10-SO(3) or a rendered set in its layout (``modelnet10-synth``, ``meshes``).

    Parameters
    ----------
    root : str
    image_size : int, optional
    views_per_model : int, optional
        Few-shot: k training views per CAD model (the test set is unchanged).
    train_split : {"train", "train_20V"}
    normalize, channels, source, class_names, label_frame :
        As :class:`equipose.data.ModelNet10SO3`.
    render : dict, optional
        When ``root`` has no data, render ``modelnet10-synth`` there first with these keyword
        arguments of :func:`equipose.render.render_modelnet10_synth` (in ``prepare_data``); a
        folder whose ``render.json`` records other settings is refused.
    batch_size, num_workers, val_fraction, seed :
        Validation = ``val_fraction`` of the training CAD models (``val_by="model"``, so that
        validation is on unseen models as the test is) or of the training views
        (``val_by="view"``: a set with one model per class, ``dataset=meshes``, where holding
        out models would hold out whole classes).
    val_by : {"model", "view"}
    in_memory : bool
        Decode every image once at ``setup`` into one uint8 array
        (:meth:`equipose.data.ModelNet10SO3.load_into_memory`) and load batches in this process
        (``num_workers`` is then 0): the same batches, without LMDB/JPEG work per step or worker
        processes competing with training for the cores. For sets that fit in memory (a rendered
        set at 64²: 4 kB an image).
    """

    image_mode = "L"  # ModelNet10-SO(3) is grayscale (the release stores gray as 3 equal channels)

    def __init__(self, root: str, image_size: int | None = None, views_per_model: int | None = None,
                 train_split: str = "train", normalize: str = "none", channels: int | None = None, source: str = "auto",
                 class_names=None, render: dict | None = None, batch_size: int = 64, num_workers: int = 0,
                 val_fraction: float = 0.1, seed: int = 0, label_frame: str = "object_to_camera", val_by: str = "model",
                 in_memory: bool = False):
        super().__init__(batch_size, num_workers, val_fraction, seed, in_memory)
        if val_by not in ("model", "view"):
            raise ValueError(f"dataset.datamodule.val_by must be 'model' (hold out CAD models) or 'view' (hold out "
                             f"views), got {val_by!r}.")
        self.val_by = val_by
        self.root, self.train_split, self.render = root, train_split, render
        self.options = dict(image_size=image_size, normalize=normalize, channels=channels, source=source,
                            class_names=class_names, label_frame=check_label_frame(label_frame, "dataset.label_frame"))
        self.views_per_model = views_per_model

    def prepare_data(self):
        if self.render is None:
            return
        from equipose.render.jobs import modelnet10_synth_settings, render_modelnet10_synth

        rendered = os.path.isdir(os.path.join(self.root, "test_20V.Rawjpg.lmdb"))
        render_or_check(self.root, rendered, render_modelnet10_synth, modelnet10_synth_settings(**self.render), self.render)

    def setup(self, stage: str | None = None):
        if self.train_set is None and stage in (None, "fit", "validate"):
            full = ModelNet10SO3(self.root, self.train_split, views_per_model=self.views_per_model, **self.options)
            if self.in_memory:
                full.load_into_memory()
            groups = [full.cad_ids[int(j)] for j in full.indices] if self.val_by == "model" else list(range(len(full)))
            self.train_set, self.val_set = self._split(full, groups)
        if self.test_set is None and stage in (None, "test", "predict", "fit", "validate"):
            self.test_set = ModelNet10SO3(self.root, "test", **self.options)
            if self.in_memory:
                self.test_set.load_into_memory()

    @property
    def class_names(self):
        ds = self.test_set or (self.train_set.dataset if self.train_set is not None else None)
        return None if ds is None else tuple(ds.class_names)

    @property
    def symmetric_classes(self) -> tuple | None:
        """Classes of a rendered folder whose test models are mostly (≥ half) rotationally
        symmetric, from ``render.json``; ``None`` when the folder has no such record (the
        official release, mesh folders)."""
        from equipose.render.jobs import read_manifest

        counts = (read_manifest(self.root) or {}).get("test_symmetries")
        if counts is None:
            return None
        per_class: dict[str, list[bool]] = {}
        for cad, n in counts.items():
            per_class.setdefault(cad.rsplit("_", 1)[0], []).append(n > 1)
        return tuple(sorted(c for c, flags in per_class.items() if 2 * sum(flags) >= len(flags)))


class SymsolDataModule(_Base):
    """SYMSOL I / II; batches carry ``rot_equiv`` padded with ``n_equiv`` (:func:`collate_symsol`);
    ``label_frame`` as :class:`equipose.data.Symsol`."""

    collate_fn = staticmethod(collate_symsol)

    def __init__(self, root: str, shapes="I", views_per_shape: int | None = None, image_size: int | None = None,
                 normalize: str = "none", batch_size: int = 64, num_workers: int = 0, val_fraction: float = 0.05,
                 seed: int = 0, label_frame: str = "object_to_camera", render: dict | None = None):
        super().__init__(batch_size, num_workers, val_fraction, seed)
        self.root, self.render = root, render
        self.options = dict(shapes=shapes, image_size=image_size, normalize=normalize,
                            label_frame=check_label_frame(label_frame, "dataset.label_frame"))
        self.views_per_shape = views_per_shape

    def prepare_data(self):
        """With ``render`` (keyword arguments of :func:`equipose.render.render_symsol`: shapes,
        train_views, test_views, image_size, seed), render the set into ``root`` when it has no
        data, and refuse a folder rendered with other settings."""
        if self.render is None:
            return
        from equipose.render.jobs import render_symsol, symsol_settings

        kwargs = dict(self.render)
        rendered = os.path.isfile(os.path.join(self.root, "test", "rotations.npz"))
        content = {k: v for k, v in kwargs.items() if k not in ("backend", "progress")}  # how, not what, is rendered
        render_or_check(self.root, rendered, lambda root, **kw: render_symsol(root, **{"progress": False, **kw}),
                        symsol_settings(**content), kwargs)

    def setup(self, stage: str | None = None):
        if self.train_set is None and stage in (None, "fit", "validate"):
            full = Symsol(self.root, "train", views_per_shape=self.views_per_shape, **self.options)
            self.train_set, self.val_set = self._split(full, list(range(len(full))))
        if self.test_set is None and stage in (None, "test", "predict", "fit", "validate"):
            self.test_set = Symsol(self.root, "test", **self.options)


class Pascal3DDataModule(_Base):
    """PASCAL3D+ with optional RenderForCNN images; validation holds out real annotated images
    (the synthetic ones stay in training). Labels are computed from the viewpoints as
    object-to-camera rotations, so ``label_frame`` can only be ``object_to_camera``.

    ``stand_in=True`` renders the PASCAL3D+-layout stand-in into ``root`` (and RenderForCNN's
    layout into ``synthetic_root``) on first use, with ``render`` (keyword arguments of
    :func:`equipose.render.pascal_job.render_pascal3d_synth`) — see :meth:`prepare_data`."""

    def __init__(self, root: str, classes=None, image_size: int = 224, synthetic_root: str | None = None,
                 synthetic_ratio: float = 0.75, augment: bool = True, normalize: str = "imagenet", batch_size: int = 64,
                 num_workers: int = 0, val_fraction: float = 0.05, seed: int = 0, label_frame: str = "object_to_camera",
                 stand_in: bool = False, render: dict | None = None):
        super().__init__(batch_size, num_workers, val_fraction, seed)
        if check_label_frame(label_frame, "dataset.label_frame") != "object_to_camera":
            raise ValueError("dataset.label_frame: PASCAL3D+ labels are computed from the annotated viewpoints as "
                             "object-to-camera rotations (equipose.data.pascal3d); only 'object_to_camera' applies.")
        self.root, self.stand_in, self.render = root, bool(stand_in), dict(render or {})
        self.options = dict(classes=classes, image_size=image_size, normalize=normalize)
        self.synthetic = dict(synthetic_root=synthetic_root, synthetic_ratio=synthetic_ratio, seed=seed)
        self.augment = augment

    def prepare_data(self):
        """With ``stand_in``, render the PASCAL3D+-layout stand-in
        (:func:`equipose.render.pascal_job.render_pascal3d_synth` with ``render``'s settings) into
        ``root`` — and RenderForCNN's layout into ``synthetic_root`` — when ``root`` is missing or
        empty; refuse a stand-in rendered with other settings. A folder that holds files and no
        ``render.json`` (the real release) is used as it is and never written into."""
        if not self.stand_in:
            return
        from equipose.render.jobs import read_manifest
        from equipose.render.pascal_job import pascal3d_synth_settings, render_pascal3d_synth

        synthetic = self.synthetic["synthetic_root"]
        rendered = os.path.isdir(self.root) and bool(os.listdir(self.root))
        if not rendered and synthetic is not None and os.path.isdir(synthetic) and os.listdir(synthetic):
            synthetic = None  # RenderForCNN images are there already: the release's stand-in alone
        # a release there (no render.json) is read as it is: Pascal3D checks its layout
        render_or_check(self.root, rendered, lambda root, **kw: render_pascal3d_synth(root, synthetic, progress=False, **kw),
                        pascal3d_synth_settings(**self.render), self.render)
        if rendered and read_manifest(self.root) is not None and synthetic is not None and not os.path.isdir(synthetic):
            raise FileNotFoundError(f"{self.root} holds the PASCAL3D+ stand-in but its RenderForCNN images "
                                    f"(dataset.datamodule.synthetic_root={synthetic}) are missing: delete {self.root} to "
                                    f"render both, or set dataset.datamodule.synthetic_root=null to train without them.")

    def setup(self, stage: str | None = None):
        if self.train_set is None and stage in (None, "fit", "validate"):
            train = Pascal3D(self.root, "train", augment=self.augment, **self.options, **self.synthetic)
            # validation: the same annotated objects (parsed once), without augmentation or synthetic images
            plain = copy.copy(train)
            plain.augment, plain.synthetic = False, []
            real_groups = [it["key"].split("#")[0] for it in plain.items]  # one group per annotated image
            real_train, real_val = self._split(plain, real_groups)
            synthetic = list(range(train.n_real, len(train)))
            self.train_set = EpochSubset(train, list(real_train.indices) + synthetic)
            self.val_set = real_val
        if self.test_set is None and stage in (None, "test", "predict", "fit", "validate"):
            self.test_set = Pascal3D(self.root, "test", augment=False, **self.options)
