"""The paper's cost table on this machine: time per frame at batch 1 and peak memory of the
paper configuration (ResNet-50, 224², L = 6), with the readout on the flat level-5 grid (its
Wigner matrix precomputed, as the paper) against the hierarchical readout. On a GPU when one
is present (CUDA events, peak allocated memory), on the CPU otherwise (wall clock; memory = the
peak resident set of a fresh process above its size once the model is loaded).

Each round runs the two readouts in turn, each in a fresh process (flat, hierarchical, flat,
hierarchical, …; ``--rounds``); a round's time is that process's median over ``--frames``
frames, and the figure is the median over the rounds with their range, the speed-up the ratio
of medians (:mod:`equipose.bench.timing`); the peak memory is the largest of the rounds'."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

import torch

from equipose import so3

from .so3 import _proc_status_bytes, _reset_peak_rss
from .timing import add_rounds_argument, fmt_range, interleave, ratio, summarize

METHODS = ("flat", "hierarchical")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    p.add_argument("--frames", type=int, default=10)
    p.add_argument("--backbone", default="resnet50")
    p.add_argument("--image-size", type=int, default=224)
    p.add_argument("--level", type=int, default=5)
    add_rounds_argument(p, default=3)


def child(method: str, device: str, frames: int, backbone: str, size: int, level: int) -> dict:
    """One method in a fresh process: per-frame time and peak memory of model + readout."""
    from equipose.platform.module import PoseModule

    dev = torch.device(device)
    torch.manual_seed(0)
    # the platform's path: PoseModule.predict_rotations with its Readout (the flat one keeps the
    # grid's Wigner matrix, as the paper)
    readout = {"method": method, "level": level, "cache_wigner": method == "flat"}
    module = PoseModule(model=dict(backbone=backbone, image_size=size), loss={"name": "mse"}, class_names=("object",),
                        readout=readout).to(dev).eval()
    x = torch.randn(1, 3, size, size, device=dev)
    cuda = dev.type == "cuda"
    if cuda:
        torch.cuda.reset_peak_memory_stats(dev)
        base = 0
    else:
        _reset_peak_rss()
        base = _proc_status_bytes("VmRSS") or 0
    def frame():
        with torch.no_grad():
            return module.predict_rotations(module(x))

    frame()  # warm-up (builds the flat readout's grid matrix)
    times = []
    for _ in range(frames):
        if cuda:
            start, end = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
            start.record()
            frame()
            end.record()
            torch.cuda.synchronize(dev)
            times.append(start.elapsed_time(end))
        else:
            t0 = time.perf_counter()
            frame()
            times.append(1e3 * (time.perf_counter() - t0))
    peak = torch.cuda.max_memory_allocated(dev) if cuda else (_proc_status_bytes("VmHWM") or 0) - base
    times.sort()
    return {"ms_per_frame": times[len(times) // 2], "peak_mib": peak / 2**20}


def run(args: argparse.Namespace) -> dict:
    result = {"device": args.device, "backbone": args.backbone, "image_size": args.image_size, "level": args.level,
              "grid_size": so3.so3_healpix_size(args.level), "rounds": args.rounds}

    def in_fresh_process(method: str):
        code = ("import json; from equipose.bench.predict import child; "
                f"print(json.dumps(child({method!r}, {args.device!r}, {args.frames}, {args.backbone!r}, {args.image_size}, {args.level})))")

        def once() -> dict:
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
            return json.loads(out.stdout.strip().splitlines()[-1])
        return once

    rounds = interleave({m: in_fresh_process(m) for m in METHODS}, args.rounds)
    for method, values in rounds.items():
        result[method] = {"ms_per_frame": summarize([v["ms_per_frame"] for v in values]),
                          "peak_mib": max(v["peak_mib"] for v in values)}
    result["speedup_hierarchical"] = ratio(result["flat"]["ms_per_frame"], result["hierarchical"]["ms_per_frame"])
    result["paper_rtx3090"] = {"ours_ms": 10.9, "ours_gb": 5.17, "i2s_ms": 28.6, "i2s_gb": 1.16}
    return result


def format_report(r: dict) -> str:
    f, h = r["flat"], r["hierarchical"]
    return "\n".join([
        f"equipose.bench predict — {r['backbone']} at {r['image_size']}², L = 6, level-{r['level']} readout "
        f"({r['grid_size']} rotations), batch 1, device {r['device']}; median of {r['rounds']} interleaved rounds (min–max)",
        f"  flat (precomputed grid matrix)  {fmt_range(f['ms_per_frame'], '.1f', ' ms/frame'):>34}  {f['peak_mib']:9.0f} MiB",
        f"  hierarchical                    {fmt_range(h['ms_per_frame'], '.1f', ' ms/frame'):>34}  {h['peak_mib']:9.0f} MiB",
        f"  hierarchical is {r['speedup_hierarchical']:.1f}x faster per frame",
        "  paper (RTX 3090): 10.9 ms and 5.17 GB (ours), 28.6 ms and 1.16 GB (image2sphere)",
    ])
