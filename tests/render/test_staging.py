"""Rendering never writes into someone's data and never leaves half a dataset."""

import os

import pytest

from equipose.render import jobs
from equipose.render.jobs import render_modelnet10_synth

TINY = dict(models_per_class=1, test_models_per_class=1, train_views=2, test_views=1, image_size=32, classes=("chair",),
            progress=False)


def test_refuses_a_folder_of_someone_elses_files(tmp_path):
    mine = tmp_path / "ModelNet10-SO3" / "train_100V.Rawjpg.lmdb"
    mine.mkdir(parents=True)
    (mine / "data.mdb").write_bytes(b"my data")
    (mine / "viewID2quat.pkl").write_bytes(b"my labels")
    with pytest.raises(FileExistsError, match="not a folder rendered by equipose"):
        render_modelnet10_synth(str(tmp_path / "ModelNet10-SO3"), **TINY)
    assert (mine / "data.mdb").read_bytes() == b"my data" and (mine / "viewID2quat.pkl").read_bytes() == b"my labels"


def test_an_interrupted_render_leaves_no_dataset(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(jobs, "_subset_train_20v", boom)  # the render stops after the LMDBs
    with pytest.raises(KeyboardInterrupt):
        render_modelnet10_synth(str(tmp_path / "out"), **TINY)
    assert os.listdir(tmp_path) == []  # neither the target nor its temporary sibling
    monkeypatch.undo()
    render_modelnet10_synth(str(tmp_path / "out"), **TINY)
    assert sorted(os.listdir(tmp_path)) == ["out"] and (tmp_path / "out" / "render.json").is_file()
    with pytest.raises(FileExistsError, match="already a rendered folder"):
        render_modelnet10_synth(str(tmp_path / "out"), **TINY)
