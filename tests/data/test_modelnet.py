import os
import pickle

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from equipose.data import MODELNET10_CLASSES, ModelNet10SO3
from equipose.data.modelnet import main as modelnet_cli
from equipose.data.modelnet import parse_key, prepare

from .formats import write_modelnet_lmdb


def _entries(classes=("bathtub", "night_stand", "toilet"), cads=2, views=6, size=32, seed=0):
    rng = np.random.default_rng(seed)
    quats = Rotation.random(len(classes) * cads * views, random_state=seed).as_quat(scalar_first=True)
    entries, i = {}, 0
    for cls in classes:
        for c in range(cads):
            for v in range(1, views + 1):
                img = np.zeros((size, size), np.uint8)
                img[: 4 + i % 20, :] = 40 + 10 * (i % 20)  # images differ: checked after decoding
                entries[f"{cls}_{c + 1:04d}.v{v:03d}"] = (img, quats[i])
                i += 1
    rng.shuffle(list(entries))
    return entries


@pytest.fixture
def release(tmp_path):
    train = _entries()
    test = _entries(views=2, seed=1)
    write_modelnet_lmdb(tmp_path, "train_100V", train)
    write_modelnet_lmdb(tmp_path, "test_20V", test)
    return tmp_path, train, test


def test_keys():
    assert parse_key("night_stand_0001.v017") == ("night_stand_0001", "night_stand")
    assert parse_key("bathtub_0107.v001") == ("bathtub_0107", "bathtub")


def test_lmdb_counts_classes_rotations_images(release):
    root, train, _ = release
    ds = ModelNet10SO3(str(root), "train", source="lmdb")
    assert len(ds) == len(train) == 36 and ds.source == "lmdb"
    for i in range(len(ds)):
        key = ds.keys[int(ds.indices[i])]
        img, quat = train[key]
        item = ds[i]
        assert MODELNET10_CLASSES[item["cls"]] == parse_key(key)[1]
        # scalar-first quaternion in the pickle → the rotation scipy gives for it
        ref = Rotation.from_quat(quat, scalar_first=True).as_matrix()
        assert np.abs(item["rot"].numpy() - ref).max() < 1e-6
        assert item["img"].shape == (1, 32, 32)
        assert np.abs(item["img"][0].numpy() * 255 - img).max() <= 4  # JPEG
    assert ModelNet10SO3(str(root), "train", image_size=16, channels=3)[0]["img"].shape == (3, 16, 16)


def test_prepare_cache_matches_lmdb(release, capsys):
    root, train, test = release
    assert modelnet_cli(["prepare", str(root)]) == 0
    assert "train: 36 images" in capsys.readouterr().out
    cached = ModelNet10SO3(str(root), "train")
    assert cached.source == "cache"
    direct = ModelNet10SO3(str(root), "train", source="lmdb")
    assert cached.keys == direct.keys and len(cached) == 36
    for i in (0, 17, 35):
        a, b = cached[i], direct[i]
        assert torch.equal(a["img"], b["img"]) and torch.equal(a["rot"], b["rot"]) and a["cls"] == b["cls"]
    assert len(ModelNet10SO3(str(root), "test")) == len(test)


def test_few_shot_views_per_cad(release):
    root, _, _ = release
    full = ModelNet10SO3(str(root), "train", source="lmdb")
    few = ModelNet10SO3(str(root), "train", views_per_model=3, source="lmdb")
    assert len(few) == 6 * 3
    keys = [few.keys[int(j)] for j in few.indices]
    assert sorted(keys) == sorted(k for k in full.keys if int(k.split(".v")[1]) <= 3)
    again = ModelNet10SO3(str(root), "train", views_per_model=3, source="lmdb")
    assert np.array_equal(few.indices, again.indices)
    with pytest.raises(ValueError, match="views_per_model"):
        ModelNet10SO3(str(root), "train", views_per_model=7, source="lmdb")


def test_class_subset(release):
    root, _, _ = release
    ds = ModelNet10SO3(str(root), "train", classes=["toilet"], source="lmdb")
    assert len(ds) == 12 and {ds[i]["cls"] for i in range(len(ds))} == {MODELNET10_CLASSES.index("toilet")}
    with pytest.raises(ValueError, match="unknown"):
        ModelNet10SO3(str(root), "train", classes=["lamp"], source="lmdb")


def test_i2s_npz(tmp_path):
    rots = Rotation.random(5, random_state=0).as_matrix().astype(np.float32)
    imgs = np.random.default_rng(0).integers(0, 255, (5, 24, 24, 1), dtype=np.uint8)
    np.savez(tmp_path / "modelnet10_test.npz", imgs=imgs, rots=rots, cat_ids=np.array([0, 1, 2, 3, 9]))
    ds = ModelNet10SO3(str(tmp_path), "test")
    assert ds.source == "npz" and len(ds) == 5
    assert torch.equal(ds[4]["rot"], torch.from_numpy(rots[4])) and ds[4]["cls"] == 9
    assert torch.allclose(ds[2]["img"][0] * 255, torch.from_numpy(imgs[2, ..., 0]).float())
    with pytest.raises(ValueError, match="CAD ids"):
        ModelNet10SO3(str(tmp_path), "test", views_per_model=2)


def test_bad_input(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        ModelNet10SO3(str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match="prepare"):
        ModelNet10SO3(str(tmp_path), "train")
    with pytest.raises(ValueError, match="split"):
        ModelNet10SO3(str(tmp_path), "val")
    img = np.zeros((8, 8), np.uint8)
    good_q = (1.0, 0.0, 0.0, 0.0)
    # a corrupt JPEG names its key
    write_modelnet_lmdb(tmp_path, "train_100V", {"chair_0001.v001": (img, good_q), "chair_0001.v002": (img, good_q)},
                        raw={"chair_0001.v002": b"not a jpeg"})
    ds = ModelNet10SO3(str(tmp_path), "train", source="lmdb")
    with pytest.raises(ValueError, match="chair_0001.v002"):
        ds[[ds.keys[int(j)] for j in ds.indices].index("chair_0001.v002")]
    with pytest.raises(ValueError, match="chair_0001.v002"):
        prepare(str(tmp_path), progress=False)
    # a pickle entry without an image
    write_modelnet_lmdb(tmp_path, "test_20V", {"desk_0001.v001": (img, good_q)}, extra_pickle={"desk_0001.v002": good_q})
    ds = ModelNet10SO3(str(tmp_path), "test", source="lmdb")
    with pytest.raises(KeyError, match="desk_0001.v002"):
        ds[1]
    # a non-unit quaternion fails, or is skipped and counted
    write_modelnet_lmdb(tmp_path, "train_20V", {"sofa_0001.v001": (img, good_q), "sofa_0001.v002": (img, (2.0, 0, 0, 0))})
    with pytest.raises(ValueError, match="sofa_0001.v002"):
        ModelNet10SO3(str(tmp_path), "train_20V")
    ds = ModelNet10SO3(str(tmp_path), "train_20V", skip_invalid=True)
    assert len(ds) == 1 and ds.skipped == 1
    # an unknown class
    write_modelnet_lmdb(tmp_path / "other", "train_100V", {"lamp_0001.v001": (img, good_q)})
    with pytest.raises(ValueError, match="lamp"):
        ModelNet10SO3(str(tmp_path / "other"), "train")
    # a truncated LMDB (data file cut short)
    write_modelnet_lmdb(tmp_path / "cut", "test_20V", {"bed_0001.v001": (img, good_q)})
    data = tmp_path / "cut" / "test_20V.Rawjpg.lmdb" / "data.mdb"
    data.write_bytes(data.read_bytes()[:100])
    with pytest.raises(ValueError, match="LMDB"):
        ModelNet10SO3(str(tmp_path / "cut"), "test")[0]
    # a corrupt pickle
    (tmp_path / "cut" / "test_20V.Rawjpg.lmdb" / "viewID2quat.pkl").write_bytes(b"garbage")
    with pytest.raises(ValueError, match="pickle"):
        ModelNet10SO3(str(tmp_path / "cut"), "test")



def test_label_frame_of_each_source(release, tmp_path):
    """LMDB, cache and npz give object-to-camera labels; a camera-to-object folder is transposed."""
    root, train, _ = release
    prepare(str(root), progress=False)
    for source in ("lmdb", "cache"):
        plain = ModelNet10SO3(str(root), "train", source=source)
        inverse = ModelNet10SO3(str(root), "train", source=source, label_frame="camera_to_object")
        for i in (0, 7):
            key = plain.key(i)
            ref = Rotation.from_quat(train[key][1], scalar_first=True).as_matrix()
            assert plain[i]["key"] == key and np.abs(plain[i]["rot"].numpy() - ref).max() < 1e-6
            assert np.abs(inverse[i]["rot"].numpy() - ref.T).max() < 1e-6
    rots = Rotation.random(3, random_state=4).as_matrix().astype(np.float32)
    npz_root = tmp_path / "npz"
    npz_root.mkdir()
    np.savez(npz_root / "modelnet10_test.npz", imgs=np.zeros((3, 8, 8, 1), np.uint8), rots=rots, cat_ids=np.array([0, 1, 2]))
    npz = ModelNet10SO3(str(npz_root), "test", label_frame="camera_to_object")
    assert npz.source == "npz"
    assert torch.equal(npz[1]["rot"], torch.from_numpy(rots[1].T.copy()))
    with pytest.raises(ValueError, match="label_frame.*object_to_camera"):
        ModelNet10SO3(str(root), "train", label_frame="world")


def test_lmdb_and_labels_that_disagree_fail_naming_file_and_key(tmp_path):
    img, q = np.zeros((8, 8), np.uint8), (1.0, 0.0, 0.0, 0.0)
    src = write_modelnet_lmdb(tmp_path / "short", "test_20V", {"bed_0001.v001": (img, q)}, extra_pickle={"bed_0001.v002": (1.0, 0, 0)})
    with pytest.raises(ValueError, match=r"viewID2quat.pkl: the quaternion of 'bed_0001.v002' must be 4 numbers"):
        ModelNet10SO3(str(tmp_path / "short"), "test")
    assert src.endswith("test_20V.Rawjpg.lmdb")
    write_modelnet_lmdb(tmp_path / "empty", "test_20V", {})
    with pytest.raises(ValueError, match="lists no image"):
        ModelNet10SO3(str(tmp_path / "empty"), "test")
    path = write_modelnet_lmdb(tmp_path / "unlabelled", "test_20V", {"bed_0001.v001": (img, q), "bed_0001.v002": (img, q)})
    table = pickle.load(open(os.path.join(path, "viewID2quat.pkl"), "rb"))
    del table["bed_0001.v002"]
    pickle.dump(table, open(os.path.join(path, "viewID2quat.pkl"), "wb"), protocol=2)
    with pytest.raises(ValueError, match=r"1 image\(s\) have no quaternion .*'bed_0001.v002'"):
        ModelNet10SO3(str(tmp_path / "unlabelled"), "test")


def test_a_truncated_data_file_is_refused_before_it_is_mapped(tmp_path):
    rng = np.random.default_rng(0)
    entries = {f"bed_0001.v{v:03d}": (rng.integers(0, 255, (64, 64), dtype=np.uint8), (1.0, 0.0, 0.0, 0.0)) for v in range(1, 40)}
    path = write_modelnet_lmdb(tmp_path, "test_20V", entries)
    data = os.path.join(path, "data.mdb")
    raw = open(data, "rb").read()
    open(data, "wb").write(raw[: len(raw) // 2])  # the meta pages survive, the data pages do not
    with pytest.raises(ValueError, match=r"data.mdb is truncated: \d+ bytes, its pages need \d+"):
        ModelNet10SO3(str(tmp_path), "test")


def test_a_cache_older_than_its_labels_is_refused(release):
    root, train, _ = release
    prepare(str(root), progress=False)
    assert ModelNet10SO3(str(root), "train").source == "cache"
    pkl = os.path.join(root, "train_100V.Rawjpg.lmdb", "viewID2quat.pkl")
    table = pickle.load(open(pkl, "rb"), encoding="latin1")
    first = sorted(table)[0]
    table[first] = [0.0, 1.0, 0.0, 0.0]  # a label changed after prepare
    pickle.dump(table, open(pkl, "wb"), protocol=2)
    with pytest.raises(ValueError, match=r"cache/train is stale: .* changed since it was prepared.*prepare"):
        ModelNet10SO3(str(root), "train")
    ds = ModelNet10SO3(str(root), "train", source="lmdb")
    assert np.allclose(ds[[ds.key(i) for i in range(len(ds))].index(first)]["rot"].numpy(), np.diag([1.0, -1.0, -1.0]), atol=1e-6)
    prepare(str(root), progress=False)
    assert ModelNet10SO3(str(root), "train").source == "cache"
