"""Images per second of the Python API (:func:`equipose.load`'s ``predict``) batched against one
image at a time, on the same images and model, in interleaved rounds.

The model is the CPU tier's recipe (EfficientNet-Lite0 cut after block 6, 64², 256 channels;
``--backbone`` / ``--image-size`` change it), untrained: the cost of a prediction does not
depend on the weights. Each round predicts ``--images`` images once batched (``--batch-size``)
and once one at a time; a figure is the median over the rounds with their range, the speed-up
the ratio of medians."""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np
import torch

from .timing import add_rounds_argument, fmt_range, interleave, ratio, summarize


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--images", type=int, default=64)
    p.add_argument("--batch-size", type=int, default=32)
    p.add_argument("--backbone", default="efficientnet_lite0")
    p.add_argument("--image-size", type=int, default=64)
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    add_rounds_argument(p, default=3)


def _predictor(backbone: str, size: int, device: str):
    from equipose.api import Predictor
    from equipose.platform.module import PoseModule

    torch.manual_seed(0)
    model = dict(backbone=backbone, image_size=size, pretrained=False, channels=256, activation_resolution=6)
    if backbone == "efficientnet_lite0":
        model["backbone_stages"] = 6
    module = PoseModule(model=model, loss={"name": "mse"}, class_names=("object",), readout={"level": 4})
    return Predictor(module, device)


def run(args) -> dict:
    if args.images < 1 or args.batch_size < 1:
        raise ValueError("--images and --batch-size must be positive.")
    predictor = _predictor(args.backbone, args.image_size, args.device)
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 256, (args.image_size, args.image_size, 3), dtype=np.uint8) for _ in range(args.images)]

    def batched():
        start = time.perf_counter()
        predictor.predict(images, batch_size=args.batch_size)
        return time.perf_counter() - start

    def one_at_a_time():
        start = time.perf_counter()
        for image in images:
            predictor.predict(image, batch_size=1)
        return time.perf_counter() - start

    batched()  # warm up both paths once
    one_at_a_time()
    times = interleave({"batched": batched, "one at a time": one_at_a_time}, args.rounds)
    per_second = {k: summarize([args.images / t for t in v]) for k, v in times.items()}
    return {"images": args.images, "batch_size": args.batch_size, "backbone": args.backbone, "image_size": args.image_size,
            "device": args.device, "threads": torch.get_num_threads(), "images_per_s": per_second,
            "speedup": ratio(per_second["batched"], per_second["one at a time"])}


def format_report(r: dict) -> str:
    ips = r["images_per_s"]
    return "\n".join([
        f"predict: {r['images']} images, {r['backbone']} at {r['image_size']}², {r['device']}, {r['threads']} threads",
        f"  batched (batch {r['batch_size']}): {fmt_range(ips['batched'], '.1f', ' img/s')}",
        f"  one at a time:       {fmt_range(ips['one at a time'], '.1f', ' img/s')}",
        f"  batched / one at a time: {r['speedup']:.2f}×"])
