import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation
from torch.utils.data import DataLoader

from equipose.data import SYMSOL_SHAPES, Symsol, collate_symsol

from .formats import write_symsol


def _set(n, k, seed):
    return Rotation.random(n * k, random_state=seed).as_matrix().reshape(n, k, 3, 3).astype(np.float32)


@pytest.fixture
def symsol(tmp_path):
    rng = np.random.default_rng(0)
    shapes = {
        "tet": ([rng.integers(0, 255, (16, 16, 3), dtype=np.uint8) for _ in range(4)], _set(4, 12, 0)),
        "cone": ([rng.integers(0, 255, (16, 16, 3), dtype=np.uint8) for _ in range(3)], _set(3, 360, 1)),
        "cylO": ([rng.integers(0, 255, (16, 16, 3), dtype=np.uint8) for _ in range(2)], _set(2, 2, 2)),
    }
    write_symsol(tmp_path, "train", shapes)
    return tmp_path, shapes


def test_items_and_equivalent_sets(symsol):
    root, shapes = symsol
    ds = Symsol(str(root), "train", shapes=["tet", "cone"])
    assert len(ds) == 7
    item = ds[5]  # cone, index 1
    assert item["cls"] == SYMSOL_SHAPES.index("cone")
    assert item["rot_equiv"].shape == (360, 3, 3)
    assert torch.equal(item["rot_equiv"], torch.from_numpy(shapes["cone"][1][1]))
    assert torch.equal(item["rot"], item["rot_equiv"][0])
    png = shapes["cone"][0][1]
    assert torch.equal((item["img"] * 255).round().byte().permute(1, 2, 0), torch.from_numpy(png))  # PNG is lossless
    assert len(Symsol(str(root), "train", shapes=["tet", "cone"], views_per_shape=2)) == 4
    assert len(Symsol(str(root), "train", shapes=["cylO"])) == 2


def test_collate_pads_sets_and_counts(symsol):
    root, _ = symsol
    ds = Symsol(str(root), "train", shapes=["tet", "cone"], image_size=8)
    batch = next(iter(DataLoader(ds, batch_size=7, collate_fn=collate_symsol)))
    assert batch["img"].shape == (7, 3, 8, 8)
    assert batch["rot_equiv"].shape == (7, 360, 3, 3)
    assert batch["n_equiv"].tolist() == [12] * 4 + [360] * 3
    assert torch.equal(batch["rot_equiv"][0, 12:], batch["rot_equiv"][0, :1].expand(348, 3, 3))


def test_bad_input(symsol, tmp_path):
    root, _ = symsol
    with pytest.raises(ValueError, match="shapes"):
        Symsol(str(root), "train", shapes=["dodeca"])
    with pytest.raises(ValueError, match="icosa"):
        Symsol(str(root), "train", shapes=["icosa"])  # not in this fixture's npz
    with pytest.raises(FileNotFoundError, match="render symsol"):
        Symsol(str(root), "test")
    with pytest.raises(ValueError, match="split"):
        Symsol(str(root), "val")
    (root / "train" / "images" / "tet_00002.png").unlink()
    with pytest.raises(FileNotFoundError, match="tet_00002.png"):
        Symsol(str(root), "train", shapes=["tet"])[2]
    bad = _set(1, 2, 3)
    bad[0, 1] *= 2
    write_symsol(tmp_path / "bad", "train", {"tet": ([np.zeros((4, 4, 3), np.uint8)], bad)})
    with pytest.raises(ValueError, match="rotation"):
        Symsol(str(tmp_path / "bad"), "train", shapes=["tet"])


def test_label_frame_camera_to_object_transposes_every_equivalent(symsol):
    root, shapes = symsol
    ds = Symsol(str(root), "train", shapes=["tet"], label_frame="camera_to_object")
    item = ds[2]
    assert torch.equal(item["rot_equiv"], torch.from_numpy(shapes["tet"][1][2]).transpose(-1, -2))
    assert item["key"] == "tet_00002" and ds.key(2) == "tet_00002"
    with pytest.raises(ValueError, match="label_frame"):
        Symsol(str(root), "train", shapes=["tet"], label_frame="sideways")


def test_a_garbage_rotations_file_is_named(symsol):
    root, _ = symsol
    (root / "train" / "rotations.npz").write_bytes(b"PK\x03\x04 not really a zip")
    with pytest.raises(ValueError, match=r"rotations.npz is not a readable rotations.npz") as err:
        Symsol(str(root), "train", shapes=["tet"])
    assert "allow_pickle" not in str(err.value)
    np.savez(root / "train" / "rotations.npz", tet=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ValueError, match=r"\['tet'\] is not an array of numbers"):
        Symsol(str(root), "train", shapes=["tet"])
