import json

import numpy as np
import pytest
import torch

from equipose.platform import ModelNet10DataModule, Pascal3DDataModule, SymsolDataModule
from equipose.render import render_symsol

from ..data.test_pascal3d import pascal  # noqa: F401 - fixture
from ..data.formats import write_modelnet_lmdb


def _release(root, cads=10, views=4):
    from scipy.spatial.transform import Rotation

    q = Rotation.random(cads * views * 2, random_state=0).as_quat(scalar_first=True)
    img = np.zeros((16, 16), np.uint8)
    train = {f"chair_{c:04d}.v{v:03d}": (img, q[c * views + v - 1]) for c in range(1, cads + 1) for v in range(1, views + 1)}
    test = {f"sofa_{c:04d}.v001": (img, q[-c]) for c in range(1, 4)}
    write_modelnet_lmdb(root, "train_100V", train)
    write_modelnet_lmdb(root, "test_20V", test)


def test_modelnet_validation_by_cad_model(tmp_path):
    _release(tmp_path)
    dm = ModelNet10DataModule(str(tmp_path), image_size=8, batch_size=5, val_fraction=0.2, seed=1, num_workers=2)
    dm.setup("fit")
    base = dm.train_set.dataset
    train_cads = {base.cad_ids[int(base.indices[i])] for i in dm.train_set.indices}
    val_cads = {base.cad_ids[int(base.indices[i])] for i in dm.val_set.indices}
    assert len(val_cads) == 2 and len(train_cads) == 8 and not train_cads & val_cads
    batch = next(iter(dm.train_dataloader()))  # two worker processes, each opening the LMDB once
    assert batch["img"].shape == (5, 1, 8, 8) and batch["rot"].shape == (5, 3, 3)
    assert len(dm.test_set) == 3
    few = ModelNet10DataModule(str(tmp_path), views_per_model=2, val_fraction=0.2, seed=1)
    few.setup("fit")
    assert len(few.train_set) + len(few.val_set) == 20
    # every view of every model selected: the same split, item for item, as no selection (what
    # lets the few-shot sweep's full-data row share the default's run, outputs._without_every_view)
    most = max(sum(c == cad for c in base.cad_ids) for cad in set(base.cad_ids))
    every = ModelNet10DataModule(str(tmp_path), image_size=8, views_per_model=most, val_fraction=0.2, seed=1)
    every.setup("fit")
    assert np.array_equal(every.train_set.dataset.indices, base.indices)
    assert list(every.train_set.indices) == list(dm.train_set.indices) and list(every.val_set.indices) == list(dm.val_set.indices)


def test_modelnet_validation_by_view_keeps_every_model_in_training(tmp_path):
    """dataset=meshes (one model per class): holding out views, not models, keeps every class."""
    _release(tmp_path, cads=3, views=10)
    dm = ModelNet10DataModule(str(tmp_path), image_size=8, val_fraction=0.2, seed=1, val_by="view")
    dm.setup("fit")
    base = dm.train_set.dataset
    train_cads = {base.cad_ids[int(base.indices[i])] for i in dm.train_set.indices}
    assert len(dm.val_set) == 6 and len(dm.train_set) == 24 and train_cads == {"chair_0001", "chair_0002", "chair_0003"}
    assert not set(dm.train_set.indices) & set(dm.val_set.indices)
    by_model = ModelNet10DataModule(str(tmp_path), image_size=8, val_fraction=0.34, seed=1)
    by_model.setup("fit")
    assert len(by_model.train_set) == 20  # one of the three models held out whole
    with pytest.raises(ValueError, match="val_by must be 'model'"):
        ModelNet10DataModule(str(tmp_path), val_by="item")


def test_modelnet_renders_when_missing(tmp_path):
    dm = ModelNet10DataModule(str(tmp_path / "synth"), batch_size=4,
                              render=dict(models_per_class=1, test_models_per_class=1, train_views=2, test_views=1,
                                          image_size=16, progress=False))
    dm.prepare_data()
    dm.setup()
    assert len(dm.train_set) + len(dm.val_set) == 20 and len(dm.test_set) == 10
    assert dm.class_names[0] == "bathtub"
    again = ModelNet10DataModule(str(tmp_path / "synth"), render=dict(dm.render))
    again.prepare_data()  # same settings: the folder is reused
    assert isinstance(dm.symmetric_classes, tuple) and set(dm.symmetric_classes) <= set(dm.class_names)
    stale = ModelNet10DataModule(str(tmp_path / "synth"), render={**dm.render, "train_views": 5})
    with pytest.raises(ValueError, match=r"train_views: 2 on disk, 5 asked.*Delete .*synth"):
        stale.prepare_data()
    other_models = ModelNet10DataModule(str(tmp_path / "synth"), render={**dm.render, "models_version": 2})
    with pytest.raises(ValueError, match=r"models_version: 1 on disk, 2 asked"):
        other_models.prepare_data()
    # a render.json written before the models had versions holds version 1's models
    record = json.loads((tmp_path / "synth" / "render.json").read_text())
    assert record.pop("models_version") == 1
    (tmp_path / "synth" / "render.json").write_text(json.dumps(record))
    again.prepare_data()
    with pytest.raises(ValueError, match=r"models_version: 1 on disk, 2 asked"):
        other_models.prepare_data()
    (tmp_path / "synth" / "render.json").rename(tmp_path / "synth" / "settings.json")
    assert again.symmetric_classes is None  # no record: not known


def test_symsol_batches(tmp_path):
    render_symsol(str(tmp_path), shapes=("tet", "cone"), train_views=10, test_views=2, image_size=16, progress=False)
    dm = SymsolDataModule(str(tmp_path), shapes=["tet", "cone"], batch_size=8, val_fraction=0.1)
    dm.setup()
    assert len(dm.train_set) == 18 and len(dm.val_set) == 2
    batch = next(iter(dm.test_dataloader()))
    assert batch["rot_equiv"].shape == (4, 360, 3, 3) and batch["n_equiv"].tolist() == [12, 12, 360, 360]


def test_pascal_validation_holds_out_real_images(pascal):  # noqa: F811
    dm = Pascal3DDataModule(str(pascal), classes=["car"], image_size=16, val_fraction=0.34, batch_size=2, normalize="none")
    dm.setup()
    assert len(dm.train_set) + len(dm.val_set) == 4 and len(dm.val_set) >= 1
    assert len(dm.test_set) == 2
    assert next(iter(dm.val_dataloader()))["img"].shape[1:] == (3, 16, 16)
    assert torch.is_tensor(next(iter(dm.test_dataloader()))["rot"])


def test_the_run_summary_counts_skipped_records_by_reason(pascal):  # noqa: F811
    from equipose.platform.training import skipped_items as _skipped

    dm = Pascal3DDataModule(str(pascal), classes=["car"], image_size=16, val_fraction=0.34, batch_size=2, normalize="none")
    dm.setup()
    assert _skipped(dm)["train"] == {"occluded": 1, "no viewpoint": 1, "difficult": 1, "truncated": 1, "invalid box": 1}


def test_modelnet_in_memory_gives_the_lmdb_batches_bit_for_bit_without_workers(tmp_path):
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    q = Rotation.random(24, random_state=1).as_quat(scalar_first=True)
    train = {f"chair_{c:04d}.v{v:03d}": (rng.integers(0, 256, (16, 16), dtype=np.uint8), q[c * 4 + v - 5])
             for c in range(1, 6) for v in range(1, 5)}
    test = {f"sofa_{c:04d}.v001": (rng.integers(0, 256, (16, 16), dtype=np.uint8), q[-c]) for c in range(1, 4)}
    write_modelnet_lmdb(str(tmp_path), "train_100V", train)
    write_modelnet_lmdb(str(tmp_path), "test_20V", test)
    kwargs = dict(image_size=12, batch_size=4, val_fraction=0.2, seed=3, normalize="imagenet", views_per_model=3)
    lmdb = ModelNet10DataModule(str(tmp_path), num_workers=1, **kwargs)
    memory = ModelNet10DataModule(str(tmp_path), num_workers=1, in_memory=True, **kwargs)
    for dm in (lmdb, memory):
        dm.setup("fit")
    assert memory.num_workers == 0 and memory.train_set.dataset._lmdb is None and lmdb.num_workers == 1
    for name in ("train_dataloader", "val_dataloader", "test_dataloader"):
        a, b = list(getattr(lmdb, name)()), list(getattr(memory, name)())
        assert len(a) == len(b) > 0
        for x, y in zip(a, b):
            assert x["key"] == y["key"] and torch.equal(x["img"], y["img"]) and torch.equal(x["rot"], y["rot"])


def test_in_memory_refuses_a_split_of_mixed_image_sizes_naming_the_item(tmp_path):
    from equipose.data import ModelNet10SO3

    q = np.array([1.0, 0.0, 0.0, 0.0])
    items = {"chair_0001.v001": (np.zeros((16, 16), np.uint8), q), "chair_0001.v002": (np.zeros((8, 8), np.uint8), q)}
    write_modelnet_lmdb(str(tmp_path), "train_100V", items)
    with pytest.raises(ValueError, match=r"chair_0001.v002 is 8×8, the split's first 16×16.*in_memory=false"):
        ModelNet10SO3(str(tmp_path), "train").load_into_memory()
