import json
import os
from pathlib import Path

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


def test_a_meshes_render_is_reused_for_the_same_meshes_wherever_they_are_and_refused_for_others(tmp_path, capsys):
    """--if-missing on a meshes render compares the mesh files' names and bytes, the views, the
    size and the seed (not the folder's path): the same meshes copied elsewhere reuse it; one
    changed mesh is named as a difference."""
    import json
    import shutil

    from equipose.render.__main__ import main as render_main

    folder = tmp_path / "meshes"
    folder.mkdir()
    trimesh.creation.box((1, 2, 0.5)).export(folder / "brick.stl")
    trimesh.creation.annulus(0.3, 0.6, 0.4).export(folder / "ring.off")
    args = ["--out", str(tmp_path / "out"), "--train-views", "2", "--test-views", "1", "--image-size", "16", "--no-progress",
            "--if-missing"]
    assert render_main(["meshes", str(folder), *args]) == 0
    record = json.loads((tmp_path / "out" / "render.json").read_text())
    assert record["files"] == ["brick.stl", "ring.off"] and record["folder"] == str(folder)
    stamp = os.path.getmtime(tmp_path / "out" / "render.json")
    shutil.copytree(folder, tmp_path / "elsewhere")
    capsys.readouterr()
    assert render_main(["meshes", str(tmp_path / "elsewhere"), *args]) == 0
    assert "already rendered with these settings: reused" in capsys.readouterr().out
    assert os.path.getmtime(tmp_path / "out" / "render.json") == stamp  # not rendered again
    trimesh.creation.box((1, 2, 0.6)).export(tmp_path / "elsewhere" / "brick.stl")
    assert render_main(["meshes", str(tmp_path / "elsewhere"), *args]) == 2
    assert "rendered with other settings (content:" in capsys.readouterr().err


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


# sha256 (16 hex digits) of the vertices (rounded to 1e-9) and faces of make_model(cls, 21), recorded
# before the models had versions: version 1 must stay these meshes (every table was measured on them)
# The meshes every published table (version 1) and the demo (version 2) were measured on, seed 21,
# as written by make_model under requirements.lock (manifold3d 3.5.5): vertices (float64) and faces.
# Their sha256 over (vertices rounded to 1e-9, faces) are the hashes recorded before models had
# versions, pinned below, so the stored arrays are those meshes and not merely today's output.
_MESHES = np.load(Path(__file__).parent / "data" / "synth_meshes_seed21.npz")
_VERSION_1_HASHES = {
    "bathtub": "51410a1da431fe62", "bed": "e0cfa24cb9bde083", "chair": "3150dbfbc554bf4a", "desk": "cbfd8cf899cfeb75",
    "dresser": "d0dc73588347f2a0", "monitor": "3e9b8d49083107b3", "night_stand": "b330a99f2a73a185",
    "sofa": "1a50286e80a9e5f0", "table": "bfc48da198ac0664", "toilet": "5bb8c777de06afb8",
}
_VERTEX_ATOL = 1e-6  # last-bit differences of another CPU or numpy dispatch; a changed model moves by ≫ 1e-3


def _stored(cls, version):
    key = f"{cls}_v{version}" if f"{cls}_v{version}_faces" in _MESHES else f"{cls}_v1"
    return _MESHES[f"{key}_vertices"], _MESHES[f"{key}_faces"]


def _assert_same_mesh(mesh, cls, version):
    vertices, faces = _stored(cls, version)
    assert mesh.faces.shape == faces.shape and np.array_equal(mesh.faces, faces), (cls, version, "faces")
    np.testing.assert_allclose(mesh.vertices, vertices, rtol=0, atol=_VERTEX_ATOL, err_msg=f"{cls} version {version}")


def test_the_stored_version_1_meshes_are_the_ones_recorded_before_versions_existed():
    import hashlib

    for cls, recorded in _VERSION_1_HASHES.items():
        vertices, faces = _stored(cls, 1)
        data = np.ascontiguousarray(vertices.round(9)).tobytes() + np.ascontiguousarray(faces).tobytes()
        assert hashlib.sha256(data).hexdigest()[:16] == recorded, cls


def test_version_1_models_are_the_meshes_recorded_before_versions_existed():
    for cls in SYNTH_CLASSES:
        _assert_same_mesh(make_model(cls, 21), cls, 1)
    _assert_same_mesh(make_model("desk", 21, version=1), "desk", 1)
    with pytest.raises(ValueError, match="version"):
        make_model("desk", 0, version=3)


def test_a_moved_vertex_or_a_flipped_face_is_a_different_mesh():
    mesh = make_model("chair", 21)
    moved = mesh.copy()
    moved.vertices[3] += 1e-4
    with pytest.raises(AssertionError):
        _assert_same_mesh(moved, "chair", 1)
    flipped = mesh.copy()
    flipped.faces[0] = flipped.faces[0, ::-1]
    with pytest.raises(AssertionError, match="faces"):
        _assert_same_mesh(flipped, "chair", 1)


def _first_hit(mesh, origin, direction):
    hits, _, _ = mesh.ray.intersects_location([origin], [direction])
    if len(hits) == 0:
        return None
    return float(np.min((hits - np.asarray(origin)) @ np.asarray(direction, float)))


def test_version_2_gives_desk_monitor_and_sofa_a_front_and_leaves_the_rest_unchanged():
    from equipose.render.symmetry import mesh_symmetries

    for cls in SYNTH_CLASSES:  # the stored version-2 meshes of desk, monitor and sofa; the others as version 1
        _assert_same_mesh(make_model(cls, 21, version=2), cls, 2)
    open_backs = 0
    for seed in range(20, 26):
        desk1, desk2 = make_model("desk", seed, 1), make_model("desk", seed, 2)
        assert desk2.is_watertight and len(mesh_symmetries(desk2.vertices, desk2.faces)) == 1
        # a ray through the knee space (x = 0, 70 % of the height up), front (−y) to back:
        # version 2 meets the modesty panel, version 1's knee space is open to the back
        z = desk2.bounds[0, 2] + 0.7 * desk2.extents[2]
        assert _first_hit(desk2, (0.0, -5.0, z), (0, 1, 0)) is not None, seed
        open_backs += _first_hit(desk1, (0.0, -5.0, desk1.bounds[0, 2] + 0.7 * desk1.extents[2]), (0, 1, 0)) is None
        # monitors: always a rear housing behind the screen's centre
        mon = make_model("monitor", seed, 2)
        assert mon.is_watertight and len(mesh_symmetries(mon.vertices, mon.faces)) == 1
        screen_z = mon.bounds[1, 2] - 0.25 * mon.extents[2]
        back = 5.0 - _first_hit(mon, (0.0, 5.0, screen_z), (0, -1, 0))  # y of the rearmost surface there
        front = _first_hit(mon, (0.0, -5.0, screen_z), (0, 1, 0)) - 5.0
        assert back - front > 0.08, seed  # screen (≤ 0.07 thick) and housing, not a bare panel
        # sofas stand on feet: vertical rays from below over the footprint meet the floor plane
        # only at the feet, where version 1's seat block stands on it whole
        for version, few in ((1, False), (2, True)):
            sofa = make_model("sofa", seed, version)
            assert sofa.is_watertight
            (x0, y0, z0), (x1, y1, _) = sofa.bounds
            xs, ys = np.meshgrid(np.linspace(x0, x1, 22)[1:-1], np.linspace(y0, y1, 22)[1:-1])
            origins = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, z0 - 5.0)], 1)
            hits, rays, _ = sofa.ray.intersects_location(origins, np.tile((0.0, 0.0, 1.0), (len(origins), 1)))
            on_floor = len(set(rays[hits[:, 2] < z0 + 0.01].tolist())) / len(origins)
            assert (on_floor < 0.1) == few, (seed, version, on_floor)
    assert open_backs == 6  # every version-1 desk here is open at the back


def test_the_render_cli_renders_the_asked_version_of_the_models(tmp_path, capsys):
    from equipose.render.__main__ import main

    out = tmp_path / "v2"
    assert main(["modelnet10-synth", "--out", str(out), "--models-per-class", "1", "--test-models-per-class", "1",
                 "--train-views", "2", "--test-views", "1", "--image-size", "16", "--models-version", "2",
                 "--no-progress"]) == 0
    assert json.loads((out / "render.json").read_text())["models_version"] == 2
    written = trimesh.load(out / "meshes" / "desk" / "desk_0001.off", process=False)
    assert np.allclose(written.vertices, make_model("desk", 0, version=2).vertices, atol=1e-6)
    assert not np.allclose(written.extents, make_model("desk", 0, version=1).extents, atol=1e-6) or \
        len(written.vertices) != len(make_model("desk", 0, version=1).vertices)
    with pytest.raises(SystemExit):
        main(["modelnet10-synth", "--out", str(tmp_path / "x"), "--models-version", "3"])
    assert "invalid choice: 3" in capsys.readouterr().err
    # --if-missing reuses a folder rendered with the same settings, and refuses one rendered otherwise
    args = ["modelnet10-synth", "--out", str(out), "--models-per-class", "1", "--test-models-per-class", "1",
            "--train-views", "2", "--test-views", "1", "--image-size", "16", "--no-progress", "--if-missing"]
    stamp = (out / "render.json").stat().st_mtime_ns
    assert main([*args, "--models-version", "2"]) == 0 and "reused" in capsys.readouterr().out
    assert (out / "render.json").stat().st_mtime_ns == stamp
    assert main([*args, "--models-version", "1"]) == 2
    assert "models_version: 2 there, 1 asked" in capsys.readouterr().err
    with pytest.raises(FileExistsError, match="already a rendered folder"):  # without the flag: refused
        main(args[:-1] + ["--models-version", "2"])
    sym = ["symsol", "--out", str(tmp_path / "sym"), "--shapes", "tet", "--train-views", "2", "--test-views", "1",
           "--image-size", "16", "--no-progress", "--if-missing"]
    assert main(sym) == 0 and "rendered with backend" in capsys.readouterr().out
    assert main(sym) == 0 and "reused" in capsys.readouterr().out
    assert main([*sym, "--seed", "1"]) == 2 and "seed: 0 there, 1 asked" in capsys.readouterr().err
