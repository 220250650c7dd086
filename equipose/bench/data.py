"""Data pipeline throughput: rendering (EGL vs the ray-casting fallback) and ModelNet10-SO(3)
loading (prepared cache vs LMDB), measured in one run on a freshly rendered set.

Every rate is the median of ``--rounds`` interleaved rounds (the two renderers in turn, the two
loaders in turn), printed with the rounds' range; ratios are ratios of medians
(:mod:`equipose.bench.timing`)."""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
from scipy.spatial.transform import Rotation

from equipose.data import ModelNet10SO3
from equipose.data.modelnet import prepare
from equipose.render import Renderer, make_model, render_modelnet10_synth

from .timing import add_rounds_argument, fmt_range, interleave, ratio, summarize


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--image-size", type=int, default=224)
    p.add_argument("--images", type=int, default=500, help="images rendered per backend")
    p.add_argument("--items", type=int, default=2000, help="dataset items read per source")
    add_rounds_argument(p)


def _render_rate(backend: str, size: int, n: int):
    """A callable rendering ``n`` views of a chair per call and returning images/s (warmed up)."""
    renderer = Renderer(size, backend)
    mesh = make_model("chair", 0)
    rots = Rotation.random(n, random_state=0).as_matrix()
    renderer.render_views(mesh.vertices, mesh.faces, rots[:2])  # warm-up

    def rate() -> float:
        t0 = time.perf_counter()
        renderer.render_views(mesh.vertices, mesh.faces, rots)
        return n / (time.perf_counter() - t0)
    return rate


def _read_rate(ds: ModelNet10SO3, n: int) -> float:
    order = np.random.default_rng(0).permutation(len(ds))[: min(n, len(ds))]
    t0 = time.perf_counter()
    for i in order:
        ds[int(i)]
    return len(order) / (time.perf_counter() - t0)


def run(args: argparse.Namespace) -> dict:
    result = {"image_size": args.image_size, "rounds": args.rounds}
    backend = Renderer(8, "auto").backend
    rates = interleave({backend: _render_rate("auto", args.image_size, args.images),
                        "trimesh": _render_rate("trimesh", args.image_size, max(args.images // 10, 10))}, args.rounds)
    result["render_images_per_s"] = {k: summarize(v) for k, v in rates.items()}
    with tempfile.TemporaryDirectory() as tmp:
        root = os.path.join(tmp, "mn")
        render_modelnet10_synth(root, models_per_class=10, test_models_per_class=1, train_views=max(args.items // 100, 2),
                                test_views=1, image_size=args.image_size, progress=False)
        lmdb_ds = ModelNet10SO3(root, "train", source="lmdb")
        t0 = time.perf_counter()
        prepare(root, splits=("train",), progress=False)
        result["prepare_s"] = time.perf_counter() - t0
        cache_ds = ModelNet10SO3(root, "train", source="cache")
        result["items"] = len(cache_ds)
        _read_rate(cache_ds, 10), _read_rate(lmdb_ds, 10)  # warm-up: open the files
        rates = interleave({"cache": lambda: _read_rate(cache_ds, args.items), "lmdb": lambda: _read_rate(lmdb_ds, args.items)},
                           args.rounds)
        result["load_items_per_s"] = {k: summarize(v) for k, v in rates.items()}
    rend, load = result["render_images_per_s"], result["load_items_per_s"]
    result["ratios"] = {f"{backend}_vs_trimesh": ratio(rend[backend], rend["trimesh"]),
                        "cache_vs_lmdb": ratio(load["cache"], load["lmdb"])}
    return result


def format_report(r: dict) -> str:
    rend, load = r["render_images_per_s"], r["load_items_per_s"]
    lines = [f"equipose.bench data — {r['image_size']}² images; median of {r['rounds']} interleaved rounds (min–max)", "",
             "Rendering (images/s):"]
    lines += [f"  {k:<8} {fmt_range(v, '.0f'):>22}" for k, v in rend.items()]
    lines += [f"ModelNet10-SO(3) loading, {r['items']} items (items/s): cache {fmt_range(load['cache'], '.0f')}, "
              f"LMDB {fmt_range(load['lmdb'], '.0f')} "
              f"(preparing the cache took {r['prepare_s']:.1f} s, once)", "Ratios: " + ", ".join(f"{k} {v:.1f}x" for k, v in r["ratios"].items())]
    return "\n".join(lines)
