"""``python -m equipose.render <job> --out DIR [options]``."""

from __future__ import annotations

import argparse
import os
import sys

from .jobs import (MANIFEST, manifest_differences, meshes_settings, modelnet10_synth_settings, read_manifest, render_meshes,
                   render_modelnet10_synth, render_symsol, symsol_settings)
from .pascal_job import pascal3d_synth_settings, render_pascal3d_synth
from .renderer import BACKENDS
from .shapes import MODEL_VERSIONS
from .solids import SOLIDS


def _reuse(out: str, wanted: dict) -> int | None:
    """--if-missing: 0 when ``out`` is already rendered with ``wanted``, 2 (with a message naming
    the differing settings) when it is rendered otherwise, ``None`` when it is not rendered."""
    found = read_manifest(out)
    if found is None:
        return None
    diff = manifest_differences(found, wanted)
    if diff:
        details = ", ".join(f"{k}: {x!r} there, {y!r} asked" for k, (x, y) in diff.items())
        print(f"{out} is already rendered with other settings ({details}; see {os.path.join(out, MANIFEST)}); "
              f"delete it to re-render, or choose another --out.", file=sys.stderr)
        return 2
    print(f"{out} is already rendered with these settings: reused")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m equipose.render", description=__doc__)
    sub = parser.add_subparsers(dest="job", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--out", required=True, help="output folder")
    common.add_argument("--image-size", type=int, default=224)
    common.add_argument("--seed", type=int, default=0)
    common.add_argument("--backend", choices=BACKENDS, default="auto")
    common.add_argument("--no-progress", action="store_true")
    common.add_argument("--if-missing", action="store_true",
                        help="reuse --out when it is already rendered with these settings "
                             "(a folder rendered otherwise is still an error)")
    p = sub.add_parser("modelnet10-synth", parents=[common], help="procedural ModelNet10 models, ModelNet10-SO(3) layout")
    p.add_argument("--models-per-class", type=int, default=20)
    p.add_argument("--test-models-per-class", type=int, default=5)
    p.add_argument("--train-views", type=int, default=100)
    p.add_argument("--test-views", type=int, default=20)
    p.add_argument("--models-version", type=int, default=1, choices=MODEL_VERSIONS,
                   help="version of the procedural models (equipose.render.shapes)")
    p = sub.add_parser("meshes", parents=[common], help="a folder of .obj/.off/.stl meshes, ModelNet10-SO(3) layout")
    p.add_argument("folder")
    p.add_argument("--train-views", type=int, default=100)
    p.add_argument("--test-views", type=int, default=20)
    p = sub.add_parser("symsol", parents=[common], help="SYMSOL shapes, raw layout with equivalent rotations")
    p.add_argument("--shapes", nargs="+", default=list(SOLIDS[:5]), choices=SOLIDS)
    p.add_argument("--train-views", type=int, default=1000)
    p.add_argument("--test-views", type=int, default=100)
    p = sub.add_parser("pascal3d-synth", parents=[common],
                       help="procedural PASCAL3D+ classes, release 1.1 layout (--out) and RenderForCNN's (--synthetic-out)")
    p.add_argument("--synthetic-out", default=None, help="RenderForCNN folder (syn_images_cropped_bkg_overlaid); not rendered if absent")
    for name, default in (("pascal-train", 40), ("pascal-val", 40), ("imagenet-train", 80), ("imagenet-val", 40),
                          ("models-per-class", 8), ("synthetic-models-per-class", 10), ("synthetic-views-per-model", 60)):
        p.add_argument(f"--{name}", type=int, default=default)
    a = parser.parse_args(argv)
    if a.job == "pascal3d-synth":
        return _pascal3d_synth(a)
    common_kw = dict(image_size=a.image_size, seed=a.seed, backend=a.backend, progress=not a.no_progress)
    # the job's own settings, given both to its render call and to the --if-missing check
    if a.job == "modelnet10-synth":
        job_kw = dict(models_per_class=a.models_per_class, test_models_per_class=a.test_models_per_class,
                      train_views=a.train_views, test_views=a.test_views, models_version=a.models_version)
        settings, render = modelnet10_synth_settings, render_modelnet10_synth
    elif a.job == "symsol":
        job_kw = dict(shapes=tuple(a.shapes), train_views=a.train_views, test_views=a.test_views)
        settings, render = symsol_settings, render_symsol
    if a.if_missing:
        if a.job == "meshes":
            wanted = meshes_settings(a.folder, a.train_views, a.test_views, image_size=a.image_size, seed=a.seed)
        else:
            wanted = settings(image_size=a.image_size, seed=a.seed, **job_kw)
        code = _reuse(a.out, wanted)
        if code is not None:
            return code
    if a.job == "meshes":
        result = render_meshes(a.folder, a.out, a.train_views, a.test_views, **common_kw)
    else:
        result = render(a.out, **job_kw, **common_kw)
    print(f"rendered with backend {result['backend']} into {a.out}: {result.get('counts', result.get('shapes'))}")
    if result.get("fallback_reason"):
        print(f"(EGL unavailable: {result['fallback_reason']})")
    return 0


def _pascal3d_synth(a) -> int:
    """The pascal3d-synth job: its images have their own sizes (``--image-size`` does not apply)."""
    job_kw = dict(pascal_train=a.pascal_train, pascal_val=a.pascal_val, imagenet_train=a.imagenet_train,
                  imagenet_val=a.imagenet_val, models_per_class=a.models_per_class,
                  synthetic_models_per_class=a.synthetic_models_per_class,
                  synthetic_views_per_model=a.synthetic_views_per_model, seed=a.seed)
    if a.if_missing:
        code = _reuse(a.out, pascal3d_synth_settings(**job_kw))
        if code is not None:
            return code
    result = render_pascal3d_synth(a.out, a.synthetic_out, backend=a.backend, progress=not a.no_progress, **job_kw)
    where = a.out + (f" and {a.synthetic_out}" if a.synthetic_out else "")
    print(f"rendered with backend {result['backend']} into {where}: {result['counts']}")
    if result.get("fallback_reason"):
        print(f"(EGL unavailable: {result['fallback_reason']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
