"""GPU check (``make gpu-check``): one script of ≤ 8 minutes for a machine with a CUDA device.

1. the CUDA-parametrised tests (``pytest -m 'not slow' -k cuda``: every test that takes the
   ``device`` fixture runs on ``cuda`` too),
2. the cost table on CUDA (``python -m equipose.bench predict --device cuda``: ms per frame and
   memory of each readout at the paper's configuration),
3. a 2-minute training-throughput run at the paper configuration (ResNet-50, 224², batch 8,
   ``trainer=gpu``'s bf16 autocast) after the per-part profile
   (``python -m equipose.bench train --device cuda --seconds 120``),

and prints one JSON object with the three results. Without a CUDA device it stops at once,
saying so.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import torch

__all__ = ["add_arguments", "run", "format_report"]

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PAPER = ["model/backbone=resnet50", "image_size=224", "batch_size=8", "model.backbone_stages=4"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--train-seconds", type=float, default=120.0)
    p.add_argument("--test-timeout", type=float, default=240.0)


def _json_of(cmd: list[str], timeout: float) -> dict:
    done = subprocess.run([sys.executable, *cmd], cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    if done.returncode:
        return {"returncode": done.returncode, "stderr": done.stderr[-2000:]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def run(args: argparse.Namespace) -> dict:
    if not torch.cuda.is_available():
        raise ValueError("make gpu-check needs a CUDA device; torch.cuda.is_available() is False on this machine.")
    out = {"device": torch.cuda.get_device_name(0), "torch": torch.__version__}
    t0 = time.perf_counter()
    tests = subprocess.run([sys.executable, "-m", "pytest", "-q", "-m", "not slow", "-k", "cuda", "-p", "no:cacheprovider"],
                           cwd=ROOT, capture_output=True, text=True, timeout=args.test_timeout)
    out["tests"] = {"returncode": tests.returncode, "summary": (tests.stdout.strip().splitlines() or [""])[-1],
                    "seconds": time.perf_counter() - t0}
    out["bench_predict"] = _json_of(["-m", "equipose.bench", "predict", "--device", "cuda", "--json"], 180)
    out["bench_train"] = _json_of(["-m", "equipose.bench", "train", "--json", "--device", "cuda", "--experiment", "none",
                                   "--seconds", str(args.train_seconds), "--override", *PAPER, "trainer=gpu",
                                   "paths.data_dir=/nonexistent"], args.train_seconds + 120)
    out["seconds"] = time.perf_counter() - t0
    return out


def format_report(r: dict) -> str:
    return json.dumps(r, indent=1)
