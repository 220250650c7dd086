"""Writers of small fixtures in the datasets' exact on-disk formats (used by the tests only)."""

import io
import os
import pickle

import lmdb
import numpy as np
from PIL import Image


def jpeg_bytes(gray: np.ndarray) -> bytes:
    """A grayscale image stored as the release stores it: a 3-channel JPEG with equal channels."""
    buf = io.BytesIO()
    Image.fromarray(np.repeat(gray[..., None], 3, axis=2)).save(buf, format="JPEG", quality=95)
    return buf.getvalue()


def write_modelnet_lmdb(root, name, entries, extra_pickle=None, raw=None):
    """``<root>/<name>.Rawjpg.lmdb`` with ``entries`` {key: (gray uint8 image, quaternion wxyz)}.

    ``raw`` {key: bytes} overrides stored values (corrupt images); ``extra_pickle`` {key: quat}
    adds pickle entries without images.
    """
    path = os.path.join(root, f"{name}.Rawjpg.lmdb")
    os.makedirs(path, exist_ok=True)
    env = lmdb.open(path, map_size=1 << 26)
    with env.begin(write=True) as txn:
        for key, (img, _) in entries.items():
            txn.put(key.encode("utf8"), (raw or {}).get(key, jpeg_bytes(img)))
    env.close()
    table = {key: list(map(float, q)) for key, (_, q) in entries.items()}
    table.update({k: list(map(float, q)) for k, q in (extra_pickle or {}).items()})
    with open(os.path.join(path, "viewID2quat.pkl"), "wb") as f:
        pickle.dump(table, f, protocol=2)  # the release was written by Python 2
    return path


def write_symsol(root, split, shapes):
    """``<root>/<split>/images/{shape}_{idx:05d}.png`` and ``rotations.npz`` from
    {shape: (list of RGB uint8 images, rotations (N, n_equiv, 3, 3))}."""
    folder = os.path.join(root, split, "images")
    os.makedirs(folder, exist_ok=True)
    for name, (images, _) in shapes.items():
        for i, img in enumerate(images):
            Image.fromarray(img).save(os.path.join(folder, f"{name}_{i:05d}.png"))
    np.savez(os.path.join(root, split, "rotations.npz"), **{n: r for n, (_, r) in shapes.items()})


def write_pascal3d_image(root, cls, source, image_id, size, objects):
    """One PASCAL3D+ image and its ``record`` annotation (MATLAB struct with a struct array of
    objects, each with a nested ``viewpoint`` struct), as the release stores them.

    ``objects``: list of dicts with class, bbox, truncated, occluded, difficult and viewpoint
    (dict of azimuth, elevation, theta, distance, focal, px, py, viewport).
    """
    import scipy.io

    ext = "jpg" if source == "pascal" else "JPEG"
    img_dir = os.path.join(root, "Images", f"{cls}_{source}")
    ann_dir = os.path.join(root, "Annotations", f"{cls}_{source}")
    os.makedirs(img_dir, exist_ok=True)
    os.makedirs(ann_dir, exist_ok=True)
    w, h = size
    rng = np.random.default_rng(abs(hash(image_id)) % (2**32))
    Image.fromarray(rng.integers(0, 255, (h, w, 3), dtype=np.uint8)).save(os.path.join(img_dir, f"{image_id}.{ext}"))
    fields = ["class", "bbox", "truncated", "occluded", "difficult", "viewpoint", "cad_index"]
    objs = np.zeros((1, len(objects)), dtype=[(f, "O") for f in fields])
    for i, o in enumerate(objects):
        for f in fields:
            value = o.get(f, 1 if f == "cad_index" else None)
            objs[0, i][f] = np.zeros((0, 0)) if value is None else value
    record = {"filename": f"{image_id}.{ext}", "folder": f"{cls}_{source}", "database": source,
              "size": {"width": w, "height": h, "depth": 3}, "objects": objs}
    scipy.io.savemat(os.path.join(ann_dir, f"{image_id}.mat"), {"record": record})


def write_pascal3d_sets(root, cls, pascal_train=(), pascal_val=(), imagenet_train=(), imagenet_val=(), negatives=()):
    """The image-set files: VOC ``{cls}_{train,val}.txt`` ("<id> <label>") and ImageNet lists."""
    main = os.path.join(root, "PASCAL", "VOCdevkit", "VOC2012", "ImageSets", "Main")
    os.makedirs(main, exist_ok=True)
    os.makedirs(os.path.join(root, "Image_sets"), exist_ok=True)
    with open(os.path.join(main, f"{cls}_train.txt"), "w") as f:
        f.writelines([f"{i}  1\n" for i in pascal_train] + [f"{i} -1\n" for i in negatives])
    with open(os.path.join(main, f"{cls}_val.txt"), "w") as f:
        f.writelines(f"{i}  1\n" for i in pascal_val)
    for part, ids in (("train", imagenet_train), ("val", imagenet_val)):
        with open(os.path.join(root, "Image_sets", f"{cls}_imagenet_{part}.txt"), "w") as f:
            f.writelines(f"{i}\n" for i in ids)
