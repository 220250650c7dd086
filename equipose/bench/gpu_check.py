"""GPU check (``make gpu-check``): one script of ≤ 10 minutes for a machine with a CUDA device.

1. the CUDA-parametrised tests (``pytest -m 'not slow' -k cuda``: every test that takes the
   ``device`` fixture runs on ``cuda`` too),
2. the cost table on CUDA (``python -m equipose.bench predict --device cuda``: ms per frame and
   peak memory of the flat level-5 readout beside the hierarchical one, at the paper's
   configuration),
3. one epoch of the paper configuration (``experiment=modelnet10_resnet50 trainer=gpu``: ResNet-50
   at 224², SGD 0.1 with Nesterov momentum on eq. 1 reduced as the paper configurations read it,
   ``bf16-mixed``) on a small set rendered at 224² in the ModelNet10-SO(3) layout
   (``--train-views`` views of 4 models per class), from scratch (torchvision's weights are a
   download): its training images/s, its peak GPU memory, its loss curve (the CSV logger's
   ``train/loss`` per step) and whether every loss was finite,

and prints one JSON object with the three results, also written to ``--out`` (default
``runs/gpu_check.json``). Without a CUDA device it stops at once, saying so.
"""

from __future__ import annotations

import argparse
import csv
import glob
import json
import math
import os
import subprocess
import sys
import time

import torch

from equipose.platform.outputs import METRICS

__all__ = ["add_arguments", "run", "format_report", "epoch_summary"]

SPEED_SUITE = False  # not timed in interleaved rounds (tests/bench/test_timing.py)

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DATA = os.path.join("data", "gpu_check_224")
RUN = os.path.join("runs", "train", "gpu_check")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--test-timeout", type=float, default=240.0)
    p.add_argument("--train-views", type=int, default=40, help="training views per model of the rendered set (default: %(default)s)")
    p.add_argument("--batch-size", type=int, default=64, help="the paper's batch (default: %(default)s)")
    p.add_argument("--out", default=os.path.join("runs", "gpu_check.json"), help="where the JSON is written too")


def _json_of(cmd: list[str], timeout: float) -> dict:
    done = subprocess.run([sys.executable, *cmd], cwd=ROOT, capture_output=True, text=True, timeout=timeout)
    if done.returncode:
        return {"returncode": done.returncode, "stderr": done.stderr[-2000:]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def epoch_summary(run_dir: str) -> dict:
    """A training run folder's epoch: images/s (optimizer steps × batch over the fit time, which
    includes its validation), the peak GPU memory, the loss curve of its CSV log and whether every
    loss was finite, the test median."""
    with open(os.path.join(run_dir, METRICS)) as f:
        record = json.load(f)
    losses = []
    for path in sorted(glob.glob(os.path.join(run_dir, "csv", "**", "metrics.csv"), recursive=True)):
        with open(path, newline="") as f:
            losses += [float(r["train/loss"]) for r in csv.DictReader(f) if r.get("train/loss") not in (None, "")]
    timing = record.get("timing", {})
    batch = (record.get("config") or {}).get("batch_size")
    images = record["global_step"] * batch if record.get("global_step") and batch else None
    return {"fit_s": timing.get("fit_s"), "images_per_s": images / timing["fit_s"] if images and timing.get("fit_s") else None,
            "cuda_peak_memory_mib": record.get("cuda_peak_memory_mib"), "loss_curve": losses,
            "all_finite": bool(losses) and all(math.isfinite(v) for v in losses),
            "test_median_deg": (record.get("test") or {}).get("median_deg")}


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
    render = subprocess.run([sys.executable, "-m", "equipose.render", "modelnet10-synth", "--out", DATA, "--image-size", "224",
                             "--models-per-class", "4", "--test-models-per-class", "1", "--train-views", str(args.train_views),
                             "--test-views", "4", "--models-version", "2", "--no-progress", "--if-missing"],
                            cwd=ROOT, capture_output=True, text=True, timeout=300)
    if render.returncode:
        out["epoch"] = {"returncode": render.returncode, "stderr": render.stderr[-2000:]}
    else:
        train = subprocess.run([sys.executable, "train.py", "experiment=modelnet10_resnet50", "trainer=gpu", "dataset=modelnet10_synth",
                                f"dataset.datamodule.root={DATA}", "model.pretrained=false", "trainer.max_epochs=1",
                                f"batch_size={args.batch_size}", "logger=csv", "skip_if_done=false", "resume=false",
                                "trainer.log_every_n_steps=1", f"hydra.run.dir={RUN}"],
                               cwd=ROOT, capture_output=True, text=True, timeout=420)
        out["epoch"] = ({"returncode": train.returncode, "stderr": train.stderr[-2000:]} if train.returncode
                        else epoch_summary(os.path.join(ROOT, RUN)))
    out["seconds"] = time.perf_counter() - t0
    try:
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
        out["written"] = args.out
    except OSError as err:
        out["written"] = f"not written ({err.strerror or err})"
    return out


def format_report(r: dict) -> str:
    return json.dumps(r, indent=1)
