import os

import numpy as np
import pytest
import trimesh

from equipose.data import ModelNet10SO3
from equipose.render import render_meshes
from equipose.render.third_party import PYBULLET_MESHES, copy_pybullet_meshes


def _fake_pybullet_data(root):
    """A folder laid out as pybullet_data, one distinct irregular (asymmetric) hull per listed mesh."""
    rng = np.random.default_rng(0)
    for path in PYBULLET_MESHES.values():
        os.makedirs(os.path.dirname(os.path.join(root, path)), exist_ok=True)
        trimesh.convex.convex_hull(rng.normal(size=(12, 3))).export(os.path.join(root, path))


def test_the_listed_meshes_become_one_file_per_class_and_render_as_classes(tmp_path):
    src, out = tmp_path / "pybullet_data", tmp_path / "meshes"
    _fake_pybullet_data(src)
    written = copy_pybullet_meshes(str(out), str(src))
    assert [os.path.basename(f) for f in written] == sorted(f"{name}.obj" for name in PYBULLET_MESHES)
    for name, path in PYBULLET_MESHES.items():
        with open(src / path, "rb") as a, open(out / f"{name}.obj", "rb") as b:
            assert a.read() == b.read(), name
    render_meshes(str(out), str(tmp_path / "set"), train_views=2, test_views=1, image_size=16, progress=False)
    assert set(ModelNet10SO3(str(tmp_path / "set"), "test", class_names="auto").class_names) == set(PYBULLET_MESHES)


def test_a_folder_that_is_not_pybullet_data_is_named_with_what_it_lacks(tmp_path):
    _fake_pybullet_data(tmp_path)
    os.remove(tmp_path / PYBULLET_MESHES["duck"])
    with pytest.raises(FileNotFoundError, match="lacks \\['duck.obj'\\]"):
        copy_pybullet_meshes(str(tmp_path / "out"), str(tmp_path))



def test_a_symmetric_mesh_is_refused_by_name(tmp_path):
    _fake_pybullet_data(tmp_path)
    trimesh.creation.box((1.0, 2.0, 3.0)).export(tmp_path / PYBULLET_MESHES["mug"])
    with pytest.raises(ValueError, match="mug.obj \\(mug\\) has a rotational symmetry"):
        copy_pybullet_meshes(str(tmp_path / "out"), str(tmp_path))


def test_the_cli_answers_help_and_a_bad_folder_in_one_line(tmp_path, capsys, monkeypatch):
    """``python -m equipose.render.third_party``: --help prints the help (it once copied the
    meshes into a folder named --help); a folder that is not pybullet_data is one line, exit 2;
    the copy itself is :func:`copy_pybullet_meshes`'s (tested above)."""
    from equipose.render.third_party import main

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0 and "usage: python -m equipose.render.third_party" in capsys.readouterr().out
    assert os.listdir(tmp_path) == []  # no folder named --help
    assert main([str(tmp_path / "out"), "--data-path", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("[equipose] error: ") and "lacks" in err and len(err.strip().splitlines()) == 1
