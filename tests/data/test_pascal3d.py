import math

import numpy as np
import pytest
import torch
from PIL import Image

from equipose import so3
from equipose.data import EpochIndex, EpochSubset
from equipose.data.pascal3d import PASCAL_CLASSES, SYNSETS, Pascal3D, parse_synthetic_name, viewpoint_to_rotation

from .formats import write_pascal3d_image, write_pascal3d_sets


def project_3d(x3d, az, el, theta, d, f, px, py, viewport):
    """PASCAL3D+ toolkit's project_3d.m, transcribed."""
    a, e, t = math.radians(az), math.radians(el), math.radians(theta)
    c = np.array([d * math.cos(e) * math.sin(a), -d * math.cos(e) * math.cos(a), d * math.sin(e)])
    a, e = -a, -(math.pi / 2 - e)
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, math.cos(e), -math.sin(e)], [0, math.sin(e), math.cos(e)]])
    r = rx @ rz
    p = np.diag([viewport * f, viewport * f, -1]) @ np.concatenate([r, -(r @ c)[:, None]], 1)
    x = p @ np.concatenate([x3d, np.ones((len(x3d), 1))], 1).T
    x = x[:2] / x[2]
    r2 = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    x = (r2 @ x).T
    x[:, 1] *= -1
    return x + np.array([px, py])


def test_rotation_convention_matches_project_3d():
    rng = np.random.default_rng(0)
    for _ in range(20):
        az, el, th = rng.uniform(0, 360), rng.uniform(-30, 80), rng.uniform(-40, 40)
        d, f, px, py, vp = rng.uniform(3, 8), 1.0, rng.uniform(100, 300), rng.uniform(100, 300), 2000
        x3d = rng.uniform(-0.5, 0.5, (10, 3))
        ref = project_3d(x3d, az, el, th, d, f, px, py, vp)
        rot = viewpoint_to_rotation(az, el, th)
        a, e = math.radians(az), math.radians(el)
        c = np.array([d * math.cos(e) * math.sin(a), -d * math.cos(e) * math.cos(a), d * math.sin(e)])
        cam = (x3d - c) @ rot.T  # equipose camera frame: columns +x, rows +z, looking along −y
        ours = np.stack([px + vp * f * cam[:, 0] / -cam[:, 1], py + vp * f * cam[:, 2] / -cam[:, 1]], 1)
        assert np.abs(ours - ref).max() < 1e-6
        assert abs(np.linalg.det(rot) - 1) < 1e-12


def test_flip_is_the_mirrored_viewpoint():
    # a mirror-symmetric model (about x = 0) seen flipped left-right = seen from (−a, e, −θ)
    mirror_cam, mirror_model = np.diag([-1.0, 1, 1]), np.diag([-1.0, 1, 1])
    for az, el, th in [(30, 10, 5), (200, -5, -20), (90, 45, 0)]:
        assert np.allclose(viewpoint_to_rotation(-az, el, -th), mirror_cam @ viewpoint_to_rotation(az, el, th) @ mirror_model)


def _vp(az=30.0, el=10.0, th=0.0):
    return {"azimuth": az, "elevation": el, "theta": th, "distance": 5.0, "focal": 1.0, "px": 50.0, "py": 40.0, "viewport": 2000}


def _obj(cls="car", bbox=(11, 21, 60, 70), occ=0, trunc=0, diff=0, vp="default"):
    return {"class": cls, "bbox": np.array(bbox, float), "occluded": occ, "truncated": trunc, "difficult": diff,
            "viewpoint": _vp() if vp == "default" else vp}


@pytest.fixture
def pascal(tmp_path):
    write_pascal3d_image(tmp_path, "car", "pascal", "2008_000001", (100, 80), [_obj(), _obj(occ=1), _obj(cls="bus")])
    write_pascal3d_image(tmp_path, "car", "pascal", "2008_000002", (100, 80), [_obj(vp={"azimuth": 0.0, "elevation": 0.0, "theta": 0.0, "distance": 0.0})])
    write_pascal3d_image(tmp_path, "car", "pascal", "2008_000003", (100, 80), [_obj(diff=1), _obj(trunc=1), _obj(bbox=(50, 50, 40, 60))])
    write_pascal3d_image(tmp_path, "car", "imagenet", "n0001", (120, 90), [_obj(), _obj(bbox=(1, 1, 30, 30))])
    write_pascal3d_image(tmp_path, "car", "imagenet", "n0002", (120, 90), [_obj(vp=_vp(120, 20, 10))])
    write_pascal3d_image(tmp_path, "car", "pascal", "2009_000009", (100, 80), [_obj(), _obj(bbox=(5, 5, 50, 50))])
    write_pascal3d_sets(tmp_path, "car", pascal_train=["2008_000001", "2008_000002", "2008_000003"],
                        pascal_val=["2009_000009"], imagenet_train=["n0001"], imagenet_val=["n0002"], negatives=["2008_000099"])
    return tmp_path


def test_splits_counts_and_skips(pascal):
    train = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=False)
    assert len(train) == 1 + 2 + 1  # PASCAL train: one easy car; ImageNet train: 2; ImageNet val: 1
    assert train.skipped == {"occluded": 1, "no viewpoint": 1, "difficult": 1, "truncated": 1, "invalid box": 1}
    test = Pascal3D(str(pascal), "test", classes=["car"], image_size=32)
    assert len(test) == 2 and not test.augment
    item = train[0]
    assert item["img"].shape == (3, 32, 32) and item["cls"] == PASCAL_CLASSES.index("car")
    assert torch.allclose(item["rot"].double(), torch.from_numpy(viewpoint_to_rotation(30, 10, 0)), atol=1e-6)
    # the crop is the box: a box of the whole image equals the resized image
    lenient = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=False, skip_occluded=False,
                       skip_truncated=False, skip_difficult=False)
    assert len(lenient) == 4 + 3 and sum(lenient.skipped.values()) == 2


def test_augmentation_flips_the_rotation_with_the_image(pascal):
    ds = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=True, jitter=0.0)
    plain = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=False)
    seen = set()
    for epoch in range(30):
        item = ds[EpochIndex(3, epoch)]  # ImageNet val object, viewpoint (120, 20, 10), its draw of each epoch
        flipped = not torch.allclose(item["rot"], plain[3]["rot"], atol=1e-6)
        if flipped:
            assert torch.allclose(item["rot"].double(), torch.from_numpy(viewpoint_to_rotation(-120, 20, -10)), atol=1e-6)
            assert torch.allclose(item["img"], plain[3]["img"].flip(-1), atol=1e-6)
        seen.add(flipped)
    assert seen == {True, False}


def test_the_augmentation_is_a_function_of_the_seed_the_epoch_and_the_item(pascal):
    import multiprocessing

    from torch.utils.data import DataLoader

    ds = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=True, seed=7)
    again = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=True, seed=7)
    other = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=True, seed=8)
    items = [EpochIndex(i, e) for e in range(4) for i in range(len(ds))]
    first = [ds[i]["img"] for i in items]
    assert all(torch.equal(a, again[i]["img"]) for a, i in zip(first, items))  # a second dataset draws the same
    assert all(torch.equal(a, ds[i]["img"]) for a, i in zip(first, items))  # and a second read
    assert not all(torch.equal(a, other[i]["img"]) for a, i in zip(first, items))  # another seed draws otherwise
    assert not all(torch.equal(ds[EpochIndex(0, e)]["img"], first[0]) for e in range(1, 4))  # and another epoch
    # forked workers draw what this process draws (no generator state shared or inherited)
    subset = EpochSubset(ds, range(len(ds)))
    loader = DataLoader(subset, batch_size=2, sampler=[EpochIndex(i, 2) for i in range(len(ds))], num_workers=2,
                        multiprocessing_context=multiprocessing.get_context("fork"))
    assert torch.equal(torch.cat([b["img"] for b in loader]), torch.stack([ds[EpochIndex(i, 2)]["img"] for i in range(len(ds))]))


def test_synthetic_images_merged_at_ratio(pascal, tmp_path):
    syn = tmp_path / "syn" / SYNSETS["car"] / "model1"
    syn.mkdir(parents=True)
    for k, (a, e, t) in enumerate([(347, 27, -1), (10, 5, 3), (200, 15, 0), (90, 30, 2), (15, 10, -3), (45, 0, 0),
                                   (60, 12, 1), (300, 8, 4), (120, 3, -2), (5, 40, 0), (180, 20, 10), (270, 2, -5), (33, 33, 3)]):
        Image.fromarray(np.full((40, 40, 3), 20 * k, np.uint8)).save(syn / f"{SYNSETS['car']}_model1_a{a:03d}_e{e:03d}_t{t:02d}_d003.png")
    ds = Pascal3D(str(pascal), "train", classes=["car"], image_size=16, augment=False, synthetic_root=str(tmp_path / "syn"),
                  synthetic_ratio=0.75)
    assert ds.n_real == 4 and len(ds) == 4 + 12  # 75 % synthetic
    item = ds[ds.n_real]
    az, el, th = parse_synthetic_name(ds.synthetic[0][0])
    assert item["synthetic"] and torch.allclose(item["rot"].double(), torch.from_numpy(viewpoint_to_rotation(az, el, th)), atol=1e-6)
    assert parse_synthetic_name("02958343_abc_a347_e027_t-01_d003.png") == (347.0, 27.0, -1.0)


def test_rotations_are_valid(pascal):
    ds = Pascal3D(str(pascal), "train", classes=["car"], image_size=16, augment=False)
    rots = torch.stack([ds[i]["rot"] for i in range(len(ds))])
    so3.geodesic_distance(rots, rots)  # checks shapes
    assert torch.allclose(rots @ rots.transpose(-1, -2), torch.eye(3).expand_as(rots), atol=1e-5)


def test_bad_input(pascal, tmp_path):
    with pytest.raises(ValueError, match="classes"):
        Pascal3D(str(pascal), classes=["horse"])
    with pytest.raises(FileNotFoundError, match="image set"):
        Pascal3D(str(pascal), classes=["bus"])
    with pytest.raises(FileNotFoundError, match="does not exist"):
        Pascal3D(str(tmp_path / "none"))
    mat = pascal / "Annotations" / "car_imagenet" / "n0002.mat"
    good = mat.read_bytes()
    for cut in (64, 127, len(good) // 2):  # a truncated file: one line naming it, whatever scipy's reader raises
        mat.write_bytes(good[:cut])
        with pytest.raises(ValueError, match=r"n0002.mat is not a readable PASCAL3D\+ annotation") as err:
            Pascal3D(str(pascal), classes=["car"])
        assert "\n" not in str(err.value)
    mat.write_bytes(b"garbage")
    with pytest.raises(ValueError, match="n0002.mat"):
        Pascal3D(str(pascal), classes=["car"])
    mat.write_bytes(good)
    write_pascal3d_image(pascal, "car", "imagenet", "n0002", (120, 90), [{**_obj(), "bbox": "abc"}])  # a bbox that is text
    with pytest.raises(ValueError, match=r"n0002.mat: a malformed record .*numeric bbox"):
        Pascal3D(str(pascal), classes=["car"])
    with pytest.raises(ValueError, match="_a<az>"):
        parse_synthetic_name("car.png")


def test_perspective_correction(pascal):
    from equipose.data.pascal3d import box_centre_correction

    c = box_centre_correction(100.0, -50.0, 2000.0)
    ray = np.array([100.0, -2000.0, -50.0]) / np.linalg.norm([100.0, -2000.0, -50.0])
    assert np.allclose(c @ ray, [0, -1, 0]) and np.isclose(np.linalg.det(c), 1)
    assert np.isclose(np.degrees(np.arccos((np.trace(c) - 1) / 2)), np.degrees(np.arctan(np.hypot(100, 50) / 2000)))
    assert np.allclose(box_centre_correction(0.0, 0.0, 2000.0), np.eye(3))
    plain = Pascal3D(str(pascal), "train", classes=["car"], image_size=16, augment=False)
    fixed = Pascal3D(str(pascal), "train", classes=["car"], image_size=16, augment=False, perspective_correction=True)
    # box (11, 21, 60, 70) → centre (35, 45) vs principal point (50, 40) at f·M = 2000
    expected = box_centre_correction(35.0 - 50.0, 45.0 - 40.0, 2000.0) @ plain[0]["rot"].double().numpy()
    assert np.allclose(fixed[0]["rot"].numpy(), expected, atol=1e-6)


def test_bad_records_are_counted_by_reason_and_bad_image_sets_named(pascal):
    write_pascal3d_image(pascal, "car", "pascal", "2010_000001", (100, 80),
                         [_obj(vp=_vp(float("nan"), 10, 0)), _obj(bbox=(150, 10, 180, 40)), _obj()])
    main = pascal / "PASCAL" / "VOCdevkit" / "VOC2012" / "ImageSets" / "Main" / "car_train.txt"
    main.write_text(main.read_text() + "2010_000001  1\n")
    train = Pascal3D(str(pascal), "train", classes=["car"], image_size=32, augment=False)
    assert train.skipped["non-finite viewpoint"] == 1 and train.skipped["box outside the image"] == 1
    assert len(train) == 4 + 1  # the good object of the new image is kept
    assert all(np.isfinite(train[i]["rot"].numpy()).all() for i in range(len(train)))
    main.write_text(main.read_text() + "2010_000002  yes\n")
    with pytest.raises(ValueError, match=r"car_train.txt, line \d+: expected '<image id> <-1\|0\|1>', got '2010_000002  yes'"):
        Pascal3D(str(pascal), "train", classes=["car"])
