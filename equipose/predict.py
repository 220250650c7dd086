"""``python -m equipose.predict INPUT [INPUT ...] --ckpt PATH [--cls NAME] [--json] [--plots DIR]``

Predicts the rotation of the object in each image with a trained checkpoint: INPUT is an image
file, a folder (its images, sorted) or a glob pattern. Images are fed as in training — the
checkpoint's image size, channels (grayscale models see the image in gray) and normalisation.
Rotations are **object-to-camera** (the label frame of every dataset,
:mod:`equipose.data.label_frame`) and equal :meth:`PoseModule.predict_rotations` on the same
input, read out with the checkpoint's readout (``--level`` / ``--readout`` change it). A thin shell
over the Python API (:func:`equipose.load`), batched (``--batch-size``) on ``--device``.

Prints a table (matrix, scalar-first quaternion, e3nn Y-X-Y and Z-Y-Z Euler angles in degrees)
or, with ``--json``, one JSON list with an object per image: ``image`` (the path as given),
``rotation`` (3 × 3, nested lists), ``quaternion_wxyz``, ``euler_yxy_deg``, ``euler_zyz_deg``,
``class``. With ``--plots DIR`` (and only then) saves ``<DIR>/<image stem>_prediction.png`` (:func:`plot_names`: images of one stem in
several folders are named by their path, ``a__img_prediction.png``, so that no figure overwrites
another): the image beside its SO(3) distribution
(Mollweide of the first two Euler angles, colour = the third) with the prediction marked.
An unreadable image, a folder that holds no image and a ``--plots`` folder that cannot be
written are each reported in one line while everything else is still predicted and printed
(exit status 1).
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys

import torch

from equipose import so3
from equipose.data.images import MIN_IMAGE_SIDE, load_image
from equipose.platform.plots import close, plot_prediction

__all__ = ["predict_images", "collect_images", "load_image", "plot_names", "IMAGE_EXTENSIONS", "MIN_IMAGE_SIDE", "main"]

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


def collect_images(inputs, skipped: list[str] | None = None) -> list[str]:
    """Image paths from files, folders (their images with :data:`IMAGE_EXTENSIONS`, sorted) and
    glob patterns, in the order given.

    A folder that holds no image raises ``FileNotFoundError`` — or, when a ``skipped`` list is
    given, is noted there (one message) while the other inputs are still collected.
    """
    paths: list[str] = []
    for item in inputs:
        if any(c in item for c in "*?[") and not os.path.exists(item):
            found = sorted(glob.glob(item, recursive=True))
            if not found:
                raise FileNotFoundError(f"no file matches the pattern {item!r}.")
            paths.extend(p for p in found if os.path.isfile(p))
        elif os.path.isdir(item):
            # its images, less the figures this command wrote there before (<stem>_prediction.png)
            found = sorted(os.path.join(item, f) for f in os.listdir(item)
                           if f.lower().endswith(IMAGE_EXTENSIONS) and not f.endswith("_prediction.png"))
            if not found:
                message = f"folder {item} holds no image (looked for {', '.join(IMAGE_EXTENSIONS)})."
                if skipped is None:
                    raise FileNotFoundError(message)
                skipped.append(message)
            paths.extend(found)
        elif os.path.isfile(item):
            paths.append(item)
        else:
            raise FileNotFoundError(f"image {item} does not exist.")
    return paths


def predict_images(paths, ckpt: str, cls: str | None = None, readout: dict | None = None, plot_level: int = 3,
                   batch_size: int = 32, device: str = "cpu", distribution: bool = True):
    """Predict every image in batches (:meth:`equipose.api.Predictor.predict`); one dict per path,
    in order.

    Returns
    -------
    list of dict
        ``{"image": path, "rotation": (3, 3) tensor (object-to-camera), "class": str or None,
        "input": uint8 image as fed, "probabilities": (N,) or None, "grid": (N, 3, 3) or None}``
        (the distribution on the level-``plot_level`` grid where ``distribution`` and the head has
        one), or ``{"image": path, "error": message}`` for a file that could not be read.
    """
    from equipose.api import load

    predictor = load(ckpt, device, readout)
    predictor.class_index(cls, option="--cls ")  # a class the model does not know: refused before any image is read
    mode = predictor.module.data.get("image_mode", "RGB")
    out, arrays = [], []
    for path in paths:
        try:
            arrays.append(load_image(path, mode))
            out.append({"image": path})
        except ValueError as err:
            out.append({"image": path, "error": str(err)})
    if arrays:
        with_distribution = distribution and predictor.module.has_distribution
        result = predictor.predict(arrays, batch_size=batch_size, cls=cls, distribution=with_distribution, level=plot_level)
        rows = iter(range(len(result)))
        for r in out:
            if "error" in r:
                continue
            k = next(rows)
            r.update({"rotation": result.rotations[k], "class": cls, "input": result.inputs[k],
                      "probabilities": None if result.probabilities is None else result.probabilities[k], "grid": result.grid})
    return out


def plot_names(images: list[str]) -> dict[str, str]:
    """The figure's file name of each image, unique among ``images``: ``<stem>_prediction.png``,
    or where several images share a stem, their path below the folder the clashing images share,
    its separators written ``__`` (``a/img.png``, ``b/img.png`` → ``a__img_prediction.png``,
    ``b__img_prediction.png``); a name still taken gains ``_2``, ``_3``, …"""
    stem = lambda p: os.path.splitext(os.path.basename(p))[0]  # noqa: E731
    by_stem: dict[str, list[str]] = {}
    for path in images:
        by_stem.setdefault(stem(path), []).append(path)
    names, taken = {}, set()
    for path in images:
        clash = by_stem[stem(path)]
        if len(clash) == 1:
            base = stem(path)
        else:
            root = os.path.commonpath([os.path.dirname(os.path.abspath(q)) for q in clash])
            base = os.path.splitext(os.path.relpath(os.path.abspath(path), root))[0].replace(os.sep, "__")
        name, k = f"{base}_prediction.png", 1
        while name in taken:
            k += 1
            name = f"{base}_{k}_prediction.png"
        taken.add(name)
        names[path] = name
    return names


def _record(r: dict) -> dict:
    r64 = r["rotation"].double()
    return {"image": r["image"], "class": r["class"], "rotation": r64.tolist(),
            "quaternion_wxyz": so3.matrix_to_quaternion(r64).tolist(),
            "euler_yxy_deg": torch.rad2deg(torch.stack(so3.matrix_to_angles(r64))).tolist(),
            "euler_zyz_deg": torch.rad2deg(so3.matrix_to_euler_zyz(r64)).tolist()}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.predict", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+", metavar="INPUT", help="image files, folders or glob patterns")
    p.add_argument("--ckpt", required=True, help="a Lightning checkpoint of equipose (runs/.../checkpoints/*.ckpt)")
    p.add_argument("--cls", default=None, help="class name, for models with a class embedding")
    p.add_argument("--readout", default=None, choices=so3.READOUT_METHODS, help="readout method (default: the checkpoint's)")
    p.add_argument("--level", type=int, default=None, help="SO(3) HEALPix level of the readout (default: the checkpoint's)")
    p.add_argument("--json", action="store_true", help="print one JSON list instead of the table")
    p.add_argument("--plots", default=None, help="save <image stem>_prediction.png for each image into this folder "
                                                  "(default: no figure)")
    p.add_argument("--no-plots", action="store_true", help="save no figure (the default; kept for scripts that pass it)")
    p.add_argument("--batch-size", type=int, default=32, help="images per forward pass (default 32)")
    p.add_argument("--device", default="cpu", help="where to run: cpu, cuda, cuda:1, ... (default cpu)")
    a = p.parse_args(argv)
    readout = {k: v for k, v in (("method", a.readout), ("level", a.level)) if v is not None}
    skipped: list[str] = []
    paths = collect_images(a.inputs, skipped)
    if not paths:  # every input was an empty folder
        raise FileNotFoundError(" ".join(skipped))
    for message in skipped:
        print(f"[equipose] {message} The other inputs are predicted.", file=sys.stderr)
    plots = a.plots is not None and not a.no_plots
    results = predict_images(paths, a.ckpt, a.cls, readout or None, batch_size=a.batch_size, device=a.device,
                             distribution=plots)
    records, failed = [], len(skipped)
    names = plot_names([r["image"] for r in results])
    plots_error = None  # the first failure to write a figure: reported once, after the rotations
    for r in results:
        if "error" in r:
            failed += 1
            print(f"[equipose] {r['error']}", file=sys.stderr)
            if a.json:
                records.append({"image": r["image"], "error": r["error"]})
            continue
        rec = _record(r)
        if plots and plots_error is None:
            png = os.path.join(a.plots, names[r["image"]])
            try:
                os.makedirs(a.plots, exist_ok=True)
                close(plot_prediction(r["input"], r["probabilities"], r["grid"], r["rotation"], png,
                                      os.path.basename(r["image"])))
                rec["plot"] = png
            except OSError as err:  # a folder that cannot be written: the rotations still print
                plots_error = f"--plots {a.plots}: cannot write the figures there ({err.strerror or err}); " \
                              "the rotations are printed without them. Pass --plots a writable folder, or --no-plots."
        records.append(rec)
        if not a.json:
            print(f"{r['image']}\n  rotation (object-to-camera):\n"
                  + "\n".join("    " + " ".join(f"{v:+.4f}" for v in row) for row in rec["rotation"]))
            print(f"  quaternion (w, x, y, z): {' '.join(f'{v:+.4f}' for v in rec['quaternion_wxyz'])}")
            print(f"  Euler Y-X-Y (deg): {' '.join(f'{v:+.2f}' for v in rec['euler_yxy_deg'])}   "
                  f"Z-Y-Z (deg): {' '.join(f'{v:+.2f}' for v in rec['euler_zyz_deg'])}")
            if "plot" in rec:
                print(f"  figure: {rec['plot']}")
    if a.json:
        print(json.dumps(records, indent=1))
    if plots_error:
        print(f"[equipose] {plots_error}", file=sys.stderr)
    return 1 if failed or plots_error else 0


def _cli() -> int:
    """``main`` with the refusals (no such checkpoint or input, a bad ``--cls``) as one line."""
    try:
        return main()
    except (FileNotFoundError, ValueError) as err:
        print(f"[equipose] error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(_cli())
