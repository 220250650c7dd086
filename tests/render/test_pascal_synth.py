"""The PASCAL3D+ stand-in: its camera against ``project_3d``, its layout read by the loader, and the
convention chain — a model point rendered at a known viewpoint lands, after the writer's record →
the loader's label → the box crop, where the label says."""

import json
import os

import numpy as np
import pytest
import scipy.io
import torch
import trimesh
from PIL import Image
from scipy.spatial.transform import Rotation

from equipose.data import pascal3d
from equipose.data.pascal3d import PASCAL_CLASSES, SYNSETS, Pascal3D, parse_synthetic_name
from equipose.render import pascal_job
from equipose.render.pascal_camera import cad_to_camera, camera_to_pixels
from equipose.render.pascal_job import (pascal3d_synth_settings, render_annotated_image, render_pascal3d_synth,
                                        render_synthetic_image, write_annotated_image)
from equipose.render.pascal_shapes import PASCAL_SYNTH_CLASSES, PascalModel, make_pascal_model
from equipose.render.perspective import PerspectiveRenderer
from equipose.render.writers import write_pascal3d_image_sets

from ..data.test_pascal3d import project_3d

SIZE = 128  # the loader's crop size in these tests
MARKERS = np.array([[0.6, -0.4, 0.3], [-0.5, 0.3, -0.2], [0.1, 0.5, 0.55], [-0.3, -0.5, -0.45]])  # CAD points
COLOURS = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1.0, 1.0, 0]])
RADIUS = 0.07
MIRROR = np.diag([-1.0, 1.0, 1.0])  # the CAD frame's left-right mirror (x → −x)


@pytest.fixture(scope="module")
def renderer():
    return PerspectiveRenderer("egl")


def _marker_model(points=MARKERS) -> PascalModel:
    """Four coloured spheres at known CAD points (no normalisation: the points are where they are)."""
    meshes = [trimesh.creation.icosphere(subdivisions=2, radius=RADIUS).apply_translation(p) for p in points]
    colors = np.concatenate([np.tile(c, (len(m.vertices), 1)) for m, c in zip(meshes, COLOURS)])
    mesh = trimesh.util.concatenate(meshes)
    return PascalModel(np.asarray(mesh.vertices), np.asarray(mesh.faces), colors)


def _blobs(img: np.ndarray) -> np.ndarray | None:
    """Centroids (4, 2) (column, row; pixel i spans [i, i + 1]) of the red, green, blue and yellow
    markers in an RGB image, or None where one is missing."""
    rgb = img.astype(float)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    masks = [(r > 40) & (r > 2 * g) & (r > 2 * b), (g > 40) & (g > 2 * r) & (g > 2 * b),
             (b > 40) & (b > 2 * r) & (b > 2 * g), (r > 40) & (g > 40) & (r > 2 * b) & (g > 2 * b)]
    out = []
    for m in masks:
        rows, cols = np.nonzero(m)
        if len(rows) < 4:
            return None
        out.append((cols.mean() + 0.5, rows.mean() + 0.5))
    return np.array(out)


def _crop_coordinates(label, points, distance, focal_pixels, px, py, box):
    """Where CAD ``points`` land in the loader's crop (SIZE²) if ``label`` is their rotation in the
    camera frame: the camera sees R X + (0, −d, 0) — the CAD origin on the axis through the
    principal point (px, py), 0-based — and the crop maps the box (x0, y0, x1, y1) onto SIZE²."""
    cam = points @ label.T + np.array([0.0, -distance, 0.0])
    u = px + focal_pixels * cam[:, 0] / -cam[:, 1]
    v = py + focal_pixels * cam[:, 2] / -cam[:, 1]
    x0, y0, x1, y1 = box
    return np.stack([(u - x0) * SIZE / (x1 - x0), (v - y0) * SIZE / (y1 - y0)], axis=1)


def _separated(renderer_points_uv) -> bool:
    d = np.linalg.norm(renderer_points_uv[:, None] - renderer_points_uv[None], axis=-1)
    return (d + np.eye(len(d)) * 1e9).min() > 14


@pytest.fixture(scope="module")
def marker_release(tmp_path_factory, renderer):
    """A release of marker images (car, PASCAL val and train), every one unoccluded and untruncated,
    the markers apart, on a black background."""
    root = str(tmp_path_factory.mktemp("markers"))
    black = lambda rng, w, h: np.zeros((h, w, 3), np.uint8)  # noqa: E731 - the background is not the convention
    real_background = pascal_job.background
    pascal_job.background = black
    try:
        model, ids = _marker_model(), {"train": [], "val": []}
        seed = 0
        for split in ("val", "train"):
            while len(ids[split]) < 6:
                seed += 1
                rng = np.random.default_rng(seed)
                image, obj = render_annotated_image(renderer, model, rng)
                if obj is None or obj["truncated"] or obj["occluded"] or obj["difficult"]:
                    continue
                vp = obj["viewpoint"]
                rot, t = cad_to_camera(vp["azimuth"], vp["elevation"], vp["theta"], vp["distance"])
                uv = camera_to_pixels(MARKERS @ rot.T + t, vp["focal"], vp["viewport"], vp["px"] - 0.5, vp["py"] - 0.5)
                if not _separated(uv):
                    continue
                image_id = f"2010_{seed:06d}"
                write_annotated_image(root, "car", "pascal", image_id, image, obj, 1)
                ids[split].append(image_id)
    finally:
        pascal_job.background = real_background
    write_pascal3d_image_sets(root, {s: {"car": v} for s, v in ids.items()}, {"train": {"car": []}, "val": {"car": []}})
    return root


def test_the_writers_camera_is_project_3d():
    rng = np.random.default_rng(0)
    for _ in range(20):
        az, el, th = rng.uniform(0, 360), rng.uniform(-30, 80), rng.uniform(-40, 40)
        d, f, px, py, vp = rng.uniform(3, 8), 1.0, rng.uniform(100, 300), rng.uniform(100, 300), 800.0
        x3d = rng.uniform(-0.5, 0.5, (10, 3))
        rot, t = cad_to_camera(az, el, th, d)
        assert np.allclose(rot @ rot.T, np.eye(3)) and np.isclose(np.linalg.det(rot), 1)
        assert np.allclose(t, [0, -d, 0])
        ours = camera_to_pixels(x3d @ rot.T + t, f, vp, px, py)
        assert np.abs(ours - project_3d(x3d, az, el, th, d, f, px, py, vp)).max() < 1e-9


def test_perspective_backends_agree_and_match_the_projection(renderer):
    rays = PerspectiveRenderer("trimesh")
    model = make_pascal_model("car", 3)
    rot, t = cad_to_camera(40, 12, 5, 20.0)
    points = model.vertices @ rot.T + t
    a, mask_a = renderer.render(points, model.faces, model.colors, 120, 90, 800.0, 55.3, 47.1)
    b, mask_b = rays.render(points, model.faces, model.colors, 120, 90, 800.0, 55.3, 47.1)
    assert (mask_a == mask_b).mean() > 0.99
    assert np.abs(a.astype(int) - b)[mask_a & mask_b].mean() < 3
    uv = camera_to_pixels(points, 1.0, 800.0, 55.3, 47.1)
    rows, cols = np.nonzero(mask_a)
    assert abs(cols.min() - uv[:, 0].min()) <= 1 and abs(cols.max() + 1 - uv[:, 0].max()) <= 1
    assert abs(rows.min() - uv[:, 1].min()) <= 1 and abs(rows.max() + 1 - uv[:, 1].max()) <= 1


def _record(root, image_id):
    rec = scipy.io.loadmat(os.path.join(root, "Annotations", "car_pascal", f"{image_id}.mat"), squeeze_me=True,
                           struct_as_record=False)["record"]
    obj = np.atleast_1d(rec.objects)[0]
    return obj, rec


def _expected(item, root, flip, corrected):
    """The markers' crop coordinates predicted from the loader's label and the image's record."""
    obj, rec = _record(root, item["key"].split("/")[1].split("#")[0])
    vp = obj.viewpoint
    width = float(rec.size.width)
    focal = vp.focal * vp.viewport
    px, py = vp.px - 0.5, vp.py - 0.5  # the record is 1-based
    x0, y0, x1, y1 = np.asarray(obj.bbox, float) - [1, 1, 0, 0]
    points = MARKERS
    if flip:  # the flipped image shows the mirrored model through the mirrored camera
        points, px, (x0, x1) = MARKERS @ MIRROR.T, width - px, (width - x1, width - x0)
    label = item["rot"].double().numpy()
    if not corrected:
        return _crop_coordinates(label, points, vp.distance, focal, px, py, (x0, y0, x1, y1))
    # the virtual camera turned to look through the box centre: the label is C R, the origin C (0, −d, 0)
    bu, bv = (x0 + x1) / 2, (y0 + y1) / 2
    ray = np.array([bu - px, -focal, bv - py])
    turn = Rotation.align_vectors([[0.0, -1.0, 0.0]], [ray / np.linalg.norm(ray)])[0].as_matrix()
    cam = points @ label.T + turn @ np.array([0.0, -vp.distance, 0.0])
    u, v = bu + focal * cam[:, 0] / -cam[:, 1], bv + focal * cam[:, 2] / -cam[:, 1]
    return np.stack([(u - x0) * SIZE / (x1 - x0), (v - y0) * SIZE / (y1 - y0)], axis=1)


def _labels(item, root, corrected):
    """The label of an item unflipped and flipped, from its record: the viewpoint's rotation, and
    the flipped one (−a, e, −θ); with ``corrected``, each turned by the smallest rotation taking
    the ray through its box centre to the optical axis (scipy's align_vectors)."""
    obj, rec = _record(root, item["key"].split("/")[1].split("#")[0])
    vp = obj.viewpoint
    x0, y0, x1, y1 = np.asarray(obj.bbox, float) - [1, 1, 0, 0]
    out = {}
    for flip in (False, True):
        rot = pascal3d.viewpoint_to_rotation(-vp.azimuth if flip else vp.azimuth, vp.elevation,
                                             -vp.theta if flip else vp.theta)
        if corrected:
            du = (x0 + x1) / 2 - (vp.px - 0.5)
            ray = np.array([-du if flip else du, -vp.focal * vp.viewport, (y0 + y1) / 2 - (vp.py - 0.5)])
            rot = Rotation.align_vectors([[0.0, -1.0, 0.0]], [ray / np.linalg.norm(ray)])[0].as_matrix() @ rot
        out[flip] = rot
    return out


def _seen(item):
    return _blobs(np.round(item["img"].permute(1, 2, 0).numpy() * 255).astype(np.uint8))


@pytest.mark.parametrize("corrected", [False, True])
def test_markers_land_where_the_label_says_in_the_crop(marker_release, corrected):
    ds = Pascal3D(marker_release, "test", classes=("car",), image_size=SIZE, normalize="none",
                  perspective_correction=corrected)
    assert len(ds) == 6
    for i in range(len(ds)):
        item = ds[i]
        seen = _seen(item)
        assert seen is not None, item["key"]
        err = np.linalg.norm(seen - _expected(item, marker_release, False, corrected), axis=1)
        assert err.max() < 2.0, (item["key"], err)


def test_a_wrong_label_is_caught(marker_release):
    # the test's power: the same check fails for a label off by 5° of azimuth
    ds = Pascal3D(marker_release, "test", classes=("car",), image_size=SIZE, normalize="none")
    item = ds[0]
    obj, _ = _record(marker_release, item["key"].split("/")[1].split("#")[0])
    vp = obj.viewpoint
    wrong = dict(item, rot=torch.from_numpy(pascal3d.viewpoint_to_rotation(vp.azimuth + 5, vp.elevation, vp.theta)))
    err = np.linalg.norm(_seen(item) - _expected(wrong, marker_release, False, False), axis=1)
    assert err.max() > 3.0


@pytest.mark.parametrize("corrected", [False, True])
def test_flipped_crops_keep_the_label_true(marker_release, monkeypatch, corrected):
    ds = Pascal3D(marker_release, "train", classes=("car",), image_size=SIZE, normalize="none", augment=True, jitter=0.0,
                  perspective_correction=corrected)
    real = np.random.default_rng
    seen_flip = set()
    for i in range(len(ds)):
        for s in range(4):  # the loader's augmentation draws from an unseeded generator: seed it
            monkeypatch.setattr(pascal3d.np.random, "default_rng", lambda *a, s=s, i=i: real([s, i]))
            item = ds[i]
            candidates = _labels(item, marker_release, corrected)
            label = item["rot"].double().numpy()
            matches = [flip for flip, ref in candidates.items() if np.allclose(label, ref, atol=2e-3)]
            assert len(matches) == 1, item["key"]  # the label is the flipped viewpoint's exactly when the image is flipped
            flip = matches[0]
            seen_flip.add(flip)
            err = np.linalg.norm(_seen(item) - _expected(item, marker_release, flip, corrected), axis=1)
            assert err.max() < 2.0, (item["key"], flip, err)
    assert seen_flip == {False, True}


def test_synthetic_images_follow_the_labels_of_their_names(renderer, tmp_path, monkeypatch):
    # RenderForCNN's crops record no box: the markers must fit the label's projection up to the
    # crop's offset and scale per axis (4 unknowns, 8 coordinates)
    monkeypatch.setattr(pascal_job, "background", lambda rng, w, h: np.zeros((h, w, 3), np.uint8))
    model = _marker_model()
    folder = tmp_path / "syn" / SYNSETS["car"] / "m0"
    folder.mkdir(parents=True)
    n = 0
    for seed in range(40):
        image, (a, e, t) = render_synthetic_image(renderer, model, np.random.default_rng(seed))
        rot, tr = cad_to_camera(a, e, t, 3)
        if not _separated(camera_to_pixels(MARKERS @ rot.T + tr, 1.0, 150.0, 64, 64)):
            continue
        Image.fromarray(image).save(folder / f"{SYNSETS['car']}_m0_a{a:03d}_e{e:03d}_t{t:03d}_d003.png")
        n += 1
    root = tmp_path / "release"  # one annotated training image: the synthetic share is counted against it
    write_pascal3d_image_sets(str(root), {"train": {"car": ["2010_000001"]}, "val": {"car": []}},
                              {"train": {"car": []}, "val": {"car": []}})
    image, obj = render_annotated_image(renderer, model, np.random.default_rng(1))
    write_annotated_image(str(root), "car", "pascal", "2010_000001", image, dict(obj, truncated=0, occluded=0, difficult=0), 1)
    ds = Pascal3D(str(root), "train", classes=("car",), image_size=SIZE, normalize="none", augment=False,
                  synthetic_root=str(tmp_path / "syn"), synthetic_ratio=0.99)
    assert ds.n_real == 1 and len(ds.synthetic) == n >= 10
    worst_right, worst_wrong = 0.0, np.inf
    for i in range(ds.n_real, len(ds)):
        item = ds[i]
        seen = _seen(item)
        a, e, t = parse_synthetic_name(item["key"])
        for label, name in ((item["rot"].double().numpy(), "right"), (pascal3d.viewpoint_to_rotation(a + 8, e, t), "wrong")):
            cam = MARKERS @ label.T + [0, -3.0, 0]
            uv = np.stack([cam[:, 0] / -cam[:, 1], cam[:, 2] / -cam[:, 1]], axis=1)
            resid = []
            for k in range(2):  # least-squares offset and scale per axis
                design = np.stack([uv[:, k], np.ones(4)], axis=1)
                coef, *_ = np.linalg.lstsq(design, seen[:, k], rcond=None)
                resid.append(seen[:, k] - design @ coef)
            r = np.abs(resid).max()
            if name == "right":
                worst_right = max(worst_right, r)
            else:
                worst_wrong = min(worst_wrong, r)
    assert worst_right < 1.5 and worst_wrong > worst_right


@pytest.fixture(scope="module")
def standin(tmp_path_factory):
    base = tmp_path_factory.mktemp("standin")
    out, syn = str(base / "PASCAL3D+_release1.1"), str(base / "syn")
    result = render_pascal3d_synth(out, syn, pascal_train=3, pascal_val=3, imagenet_train=3, imagenet_val=2,
                                   models_per_class=2, synthetic_models_per_class=1, synthetic_views_per_model=4,
                                   progress=False)
    return out, syn, result


def test_the_stand_in_is_the_release_layout_and_the_loader_reads_it(standin):
    out, syn, result = standin
    for cls in PASCAL_CLASSES:
        assert len(os.listdir(os.path.join(out, "Images", f"{cls}_pascal"))) == 6
        assert all(f.endswith(".JPEG") for f in os.listdir(os.path.join(out, "Images", f"{cls}_imagenet")))
        main = os.path.join(out, "PASCAL", "VOCdevkit", "VOC2012", "ImageSets", "Main", f"{cls}_train.txt")
        lines = [ln.split() for ln in open(main)]
        assert len(lines) == 3 * 12 and sum(flag == "1" for _, flag in lines) == 3  # every train image, its class marked
        assert len(os.listdir(os.path.join(syn, SYNSETS[cls]))) == 1
    train = Pascal3D(out, "train", image_size=32, synthetic_root=syn, synthetic_ratio=0.5)
    test = Pascal3D(out, "test", image_size=32)
    kept = train.n_real + sum(train.skipped.values())
    assert kept == 12 * 8 and len(test) + sum(test.skipped.values()) == 12 * 3  # one object an image
    assert set(train.skipped) <= {"occluded", "truncated", "difficult"}
    assert len(train.synthetic) == min(train.n_real, 12 * 4)
    assert {it["cls"] for it in train.items} == set(range(12))
    # the records hold what the release's do
    ann = os.path.join(out, "Annotations", "car_imagenet")
    rec = scipy.io.loadmat(os.path.join(ann, sorted(os.listdir(ann))[0]), squeeze_me=True, struct_as_record=False)["record"]
    obj = np.atleast_1d(rec.objects)[0]
    assert obj.__dict__.keys() >= {"class", "bbox", "truncated", "occluded", "difficult", "viewpoint", "cad_index", "view"}
    assert obj.viewpoint.__dict__.keys() >= {"azimuth", "elevation", "theta", "distance", "focal", "px", "py", "viewport"}
    assert len(np.atleast_1d(rec.imgsize)) == 3
    manifest = json.load(open(os.path.join(out, "render.json")))
    assert manifest["job"] == "pascal3d-synth" and manifest["symmetries"]["bottle"] == "continuous about z"
    assert result["counts"]["images"] == 12 * 11


def test_viewpoints_follow_the_release_distribution(tmp_path):
    rng = np.random.default_rng(0)
    views = np.array([pascal_job._viewpoint(rng) for _ in range(4000)])
    az, el, th = views.T
    assert np.histogram(az, bins=4, range=(0, 360))[0].min() > 900  # azimuth over the whole circle
    assert 0.55 < np.mean(np.abs(el - 8) < 12) < 0.9 and np.mean(el > 30) < 0.1  # mostly near the horizon
    assert np.std(th) < 5 and np.abs(th).max() <= 20


def test_a_partial_or_foreign_root_is_refused_naming_what_is_missing(standin, tmp_path):
    out, _, _ = standin
    partial = tmp_path / "partial"
    (partial / "Images").mkdir(parents=True)
    with pytest.raises(FileNotFoundError, match=r"no Annotations, Image_sets, PASCAL.VOCdevkit.VOC2012.ImageSets.Main"):
        Pascal3D(str(partial), "test")
    with pytest.raises(FileNotFoundError, match=r"stand_in=true"):
        Pascal3D(str(tmp_path / "absent"), "test")
    # the renderer never writes into a folder that holds files and no render.json (a release)
    with pytest.raises(FileExistsError, match="not a folder rendered by equipose"):
        render_pascal3d_synth(str(partial), progress=False, pascal_train=1, pascal_val=1, imagenet_train=1, imagenet_val=1)
    assert os.listdir(partial) == ["Images"]
    with pytest.raises(ValueError, match="unknown PASCAL3D.* class"):
        render_pascal3d_synth(str(tmp_path / "x"), classes=("car", "truck"), progress=False)
    with pytest.raises(TypeError, match="unknown pascal3d-synth render option"):
        pascal3d_synth_settings(image_size=64)


def test_models_differ_by_seed_and_keep_their_frame():
    for cls in PASCAL_SYNTH_CLASSES:
        a, b = make_pascal_model(cls, 0), make_pascal_model(cls, 1)
        assert a.vertices.shape != b.vertices.shape or not np.allclose(a.vertices, b.vertices)
        assert np.linalg.norm(a.vertices, axis=1).max() == pytest.approx(1.0)
        assert a.colors.shape == a.vertices.shape and ((a.colors >= 0) & (a.colors <= 1)).all()
    with pytest.raises(ValueError, match="unknown PASCAL3D"):
        make_pascal_model("truck", 0)
    # a bottle turns into itself about z; a car does not
    bottle, car = make_pascal_model("bottle", 0), make_pascal_model("car", 0)
    turn = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    nearest = lambda v, w: np.min(np.linalg.norm(v[:, None] - w[None], axis=-1), axis=1).max()  # noqa: E731
    assert nearest(bottle.vertices @ turn.T, bottle.vertices) < 0.05
    assert nearest(car.vertices @ turn.T, car.vertices) > 0.2


def test_the_cli_renders_and_reuses_with_if_missing(tmp_path, capsys):
    from equipose.render.__main__ import main

    out, syn = str(tmp_path / "PASCAL3D+_release1.1"), str(tmp_path / "syn")
    small = ["--pascal-train", "1", "--pascal-val", "1", "--imagenet-train", "1", "--imagenet-val", "1",
             "--models-per-class", "1", "--synthetic-models-per-class", "1", "--synthetic-views-per-model", "2", "--no-progress"]
    assert main(["pascal3d-synth", "--out", out, "--synthetic-out", syn, *small]) == 0
    printed = capsys.readouterr().out
    images = sum(len(os.listdir(os.path.join(out, "Images", d))) for d in os.listdir(os.path.join(out, "Images")))
    assert images == 12 * 4 and f"'images': {images}" in printed and "'synthetic': 24" in printed
    assert sum(len(files) for _, _, files in os.walk(syn)) == 24 + 1  # and its render.json
    assert main(["pascal3d-synth", "--out", out, *small, "--if-missing"]) == 0
    assert "reused" in capsys.readouterr().out
    assert main(["pascal3d-synth", "--out", out, *small[:-1], "--pascal-val", "2", "--no-progress", "--if-missing"]) == 2
    assert "pascal_val: 1 there, 2 asked" in capsys.readouterr().err
