import json

import numpy as np
import pytest
import torch
import trimesh

from equipose.data import MODELNET10_CLASSES, ModelNet10SO3, Symsol
from equipose.render import SYNTH_CLASSES, make_model, render_meshes, render_modelnet10_synth, render_symsol


def test_synthetic_models_are_watertight_and_distinct():
    assert SYNTH_CLASSES == MODELNET10_CLASSES
    for cls in SYNTH_CLASSES:
        meshes = [make_model(cls, s) for s in range(4)]
        assert all(m.is_watertight for m in meshes), cls
        extents = np.array([m.extents / m.extents.max() for m in meshes])
        assert np.unique(extents.round(3), axis=0).shape[0] == 4, cls  # proportions differ per instance
    assert np.array_equal(make_model("sofa", 2).vertices, make_model("sofa", 2).vertices)
    with pytest.raises(ValueError, match="cls"):
        make_model("lamp", 0)


def test_modelnet10_synth_in_the_official_layout(tmp_path):
    out = tmp_path / "mn"
    info = render_modelnet10_synth(str(out), models_per_class=2, test_models_per_class=1, train_views=5,
                                   test_views=3, image_size=32, progress=False)
    assert info["counts"] == {"train_100V": 100, "test_20V": 30, "train_20V": 100}
    train = ModelNet10SO3(str(out), "train", source="lmdb")
    test = ModelNet10SO3(str(out), "test")
    assert len(train) == 100 and len(test) == 30
    assert sorted({train[i]["cls"] for i in range(len(train))}) == list(range(10))
    assert set(train.cad_ids).isdisjoint(test.cad_ids)
    assert len(ModelNet10SO3(str(out), "train", views_per_model=2)) == 40
    assert (out / "meshes" / "chair" / "chair_0001.off").is_file()
    record = json.loads((out / "render.json").read_text())
    assert record["train_views"] == 5 and record["image_size"] == 32
    assert set(record["test_symmetries"]) == set(test.cad_ids) and all(n >= 1 for n in record["test_symmetries"].values())
    # deterministic by seed
    again = render_modelnet10_synth(str(tmp_path / "again"), 2, 1, 5, 3, image_size=32, progress=False)
    assert again["counts"] == info["counts"]
    other = ModelNet10SO3(str(tmp_path / "again"), "train", source="lmdb")
    for i in (0, 57):
        assert torch.equal(train[i]["img"], other[i]["img"]) and torch.equal(train[i]["rot"], other[i]["rot"])


def test_meshes_folder(tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    trimesh.creation.box((1, 2, 0.5)).export(folder / "brick.stl")
    trimesh.creation.annulus(0.3, 0.6, 0.4).export(folder / "ring.off")
    render_meshes(str(folder), str(tmp_path / "out"), train_views=4, test_views=2, image_size=32, progress=False)
    ds = ModelNet10SO3(str(tmp_path / "out"), "train", class_names="auto")
    assert ds.class_names == ("brick", "ring") and len(ds) == 8
    with pytest.raises(ValueError, match="class_names='auto'"):
        ModelNet10SO3(str(tmp_path / "out"), "train")
    with pytest.raises(FileNotFoundError, match="no .obj"):
        render_meshes(str(tmp_path / "out"), str(tmp_path / "x"), progress=False)


def test_symsol_in_the_raw_layout(tmp_path):
    render_symsol(str(tmp_path), shapes=("cube", "cone", "sphereX"), train_views=3, test_views=2, image_size=32, progress=False)
    ds = Symsol(str(tmp_path), "train", shapes=["cube", "cone", "sphereX"])
    assert len(ds) == 9
    assert [ds[i]["rot_equiv"].shape[0] for i in (0, 3, 6)] == [24, 360, 4]
    item = ds[0]
    # every equivalent is R S with S in the cube group: R⁻¹ R' is a symmetry of the unit cube
    rel = item["rot"].T @ item["rot_equiv"]
    assert torch.allclose(rel.abs().round(), rel.abs(), atol=1e-5)
    assert len(Symsol(str(tmp_path), "test", shapes=["cube"])) == 2
