"""SO(3) core: flat Wigner-D throughput and readout cost, ours against the baselines.

Measured in one run on this machine:

1. Flat Wigner-D, L = 6, ``--rotations`` rotations (default 100 000), float32:
   :func:`equipose.so3.flat_wigner` against the e3nn path
   (``o3.matrix_to_angles`` + ``o3.wigner_D`` per degree, i.e. three ``matrix_exp``).
2. Readout to level-5 precision (2 359 296 rotations, 1.875°; ``--level``) of
   Ψ̂ = flat_wigner(R) + noise:
   - ``flat_cached`` — the paper's way: the grid's (N, M) Wigner matrix precomputed once
     (its construction time reported apart), then an argmax of Ψ̂ · Wᵀ;
   - ``flat_streamed`` — the same argmax with the grid's Wigner vectors made chunk by chunk
     (memory bounded by the chunk size, no precomputation);
   - ``hierarchical`` — coarse to fine from level 2 (or the target level if lower), top-k 8,
     each score from Ψ̂'s Fourier coefficients (no Wigner vectors).
   Time per image at batch 1 and 64 (the hierarchical readout: the mean of ``REPEAT`` calls in a
   row a round, and apart the first call of the round, right after the flat readouts); peak memory of each (extra resident memory of a fresh
   process on the CPU, peak allocated memory on CUDA); on ``--images`` images the fraction where
   hierarchical and flat return rotations within one level-5 bin, and each one's median error
   against the true rotation.

Every time is the median of ``--rounds`` interleaved rounds (ours, e3nn, ours, e3nn, …; the
three readouts in turn at each batch size), printed with the rounds' range; speed-ups are
ratios of medians (:mod:`equipose.bench.timing`).
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time

import torch
from e3nn import o3

from equipose import so3

from .timing import add_rounds_argument, fmt_range, interleave, ratio, summarize, timed_rounds

LMAX = 6
REPEAT = 20  # consecutive hierarchical readouts per timed round


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rotations", type=int, default=100_000, help="rotations for the Wigner-D throughput")
    p.add_argument("--images", type=int, default=256, help="images for the agreement and error figures")
    p.add_argument("--level", type=int, default=5, help="target SO(3) HEALPix level of the readouts (paper: 5)")
    p.add_argument("--noise", type=float, default=0.25, help="std of the Gaussian noise added to each Ψ entry")
    p.add_argument("--device", default="cuda" if torch.cuda.is_available() else "cpu")
    p.add_argument("--seed", type=int, default=0)
    add_rounds_argument(p)


def _e3nn_flat_wigner(rotations: torch.Tensor, lmax: int) -> torch.Tensor:
    """The baseline: e3nn's angles and ``o3.wigner_D`` (three matrix_exp) per degree."""
    a, b, g = o3.matrix_to_angles(rotations)
    return torch.cat([math.sqrt(2 * l + 1) * o3.wigner_D(l, a, b, g).flatten(-2) for l in range(lmax + 1)], -1)


def _sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def _readout_fn(method: str, psi: torch.Tensor, level: int, grid_wigner: torch.Tensor | None):
    if method == "flat_cached":
        return lambda: so3.readout_flat(psi, level, grid_wigner=grid_wigner)
    if method == "flat_streamed":
        return lambda: so3.readout_flat(psi, level)
    return lambda: so3.readout_hierarchical(psi, level, top_k=8)


def _grid_wigner(level: int, device: torch.device) -> torch.Tensor:
    a, b, g = so3.so3_healpix_angles(level, device=device)
    return so3.flat_wigner_from_angles(a, b, g, LMAX)


def _proc_status_bytes(field: str) -> int | None:
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _reset_peak_rss() -> bool:
    """Reset the kernel's resident-set high-water mark (Linux ≥ 4.0); False where unsupported."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return _proc_status_bytes("VmHWM") is not None
    except OSError:
        return False


def peak_memory_child(method: str, batch: int, level: int, device: str) -> dict:
    """Run one readout in this (fresh) process and report its extra peak memory in MiB,
    caches it builds included (the hierarchical start level, the flat grid matrix).

    CUDA: peak allocated bytes above those allocated before. CPU: the peak resident set
    (``VmHWM``, reset just before) above the resident set before; where the reset is not
    available, ``ru_maxrss``, which can under-count small readouts.
    """
    dev = torch.device(device)
    psi = so3.flat_wigner(so3.random_rotations(batch, device=dev), LMAX)  # builds the Wigner tables
    # warm the runtime (kernels, thread pools, HEALPix tables) on the same code paths at
    # another degree, so that neither method is charged for it and the L = 6 caches still count
    warm = so3.flat_wigner(so3.random_rotations(batch, device=dev), 2)
    so3.readout_hierarchical(warm, level)
    so3.readout_flat(warm, 1)
    if dev.type == "cuda":
        torch.cuda.synchronize(dev)
        torch.cuda.reset_peak_memory_stats(dev)
        base = torch.cuda.memory_allocated(dev)
    elif _reset_peak_rss():
        base = _proc_status_bytes("VmRSS")
    else:
        base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    gw = _grid_wigner(level, dev) if method == "flat_cached" else None
    _readout_fn(method, psi, level, gw)()
    if dev.type == "cuda":
        torch.cuda.synchronize(dev)
        peak = torch.cuda.max_memory_allocated(dev)
    else:
        peak = _proc_status_bytes("VmHWM") or resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    return {"peak_mib": max(peak - base, 0) / 2**20}


def _peak_memory(method: str, batch: int, level: int, device: str) -> float:
    code = (
        "import json; from equipose.bench.so3 import peak_memory_child; "
        f"print(json.dumps(peak_memory_child({method!r}, {batch}, {level}, {device!r})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])["peak_mib"]


def run(args: argparse.Namespace) -> dict:
    device = torch.device(args.device)
    gen = torch.Generator().manual_seed(args.seed)
    rounds = args.rounds
    sync = lambda: _sync(device)  # noqa: E731
    result: dict = {"device": str(device), "torch_threads": torch.get_num_threads(), "lmax": LMAX, "rounds": rounds}

    # 1. Wigner-D throughput: ours and e3nn interleaved
    rot = so3.random_rotations(args.rotations, generator=gen).to(device)
    ours, ref = so3.flat_wigner(rot, LMAX), _e3nn_flat_wigner(rot, LMAX)
    max_diff = float((ours - ref).abs().max())
    del ours, ref
    t = timed_rounds({"ours": lambda: so3.flat_wigner(rot, LMAX), "e3nn": lambda: _e3nn_flat_wigner(rot, LMAX)},
                     rounds, warmup=0, sync=sync)  # the calls above warmed both
    result["wigner"] = {
        "rotations": args.rotations,
        "ours_s": t["ours"],
        "e3nn_s": t["e3nn"],
        "ours_rotations_per_s": args.rotations / t["ours"]["median"],
        "e3nn_rotations_per_s": args.rotations / t["e3nn"]["median"],
        "speedup": ratio(t["e3nn"], t["ours"]),
        "max_abs_diff_float32": max_diff,
    }

    # 2. readout to level-5 precision
    level = args.level
    built: list = [None]

    def build_grid():
        built[0] = None  # one grid matrix alive at a time
        sync()
        t0 = time.perf_counter()
        built[0] = _grid_wigner(level, device)
        sync()
        return time.perf_counter() - t0

    t_grid = summarize(interleave({"grid": build_grid}, rounds)["grid"])
    grid_wigner = built[0]
    truth = so3.random_rotations(args.images, generator=gen).to(device)
    noise = torch.randn(args.images, so3.wigner_dim(LMAX), generator=gen).to(device)
    psi = so3.flat_wigner(truth, LMAX) + args.noise * noise
    methods = ("flat_cached", "flat_streamed", "hierarchical")
    readout: dict = {"level": level, "grid_size": so3.so3_healpix_size(level),
                     "grid_wigner_precompute_s": t_grid, "grid_wigner_mib": grid_wigner.numel() * 4 / 2**20,
                     "noise_std": args.noise, "images": args.images}
    per: dict = {m: {} for m in methods}
    for batch in (1, 64):
        b = min(batch, args.images)
        fns = {m: _readout_fn(m, psi[:b], level, grid_wigner) for m in methods}
        # the hierarchical readout takes about a millisecond: a round times REPEAT calls in a row
        # (a stream of frames) and reports their mean; the first call after the flat readouts'
        # gigabytes of matrix products is reported apart (it pays for their cache and clock aftermath)
        hier = fns["hierarchical"]
        fns["hierarchical"] = lambda hier=hier: [hier() for _ in range(REPEAT)]
        fns["hierarchical first call"] = hier
        t = timed_rounds(fns, rounds, sync=sync)
        for m in methods:
            per[m][f"ms_per_image_batch{batch}"] = summarize(t[m]["rounds"], scale=1e3 / b / (REPEAT if m == "hierarchical" else 1))
        per["hierarchical"][f"first_call_ms_per_image_batch{batch}"] = summarize(t["hierarchical first call"]["rounds"],
                                                                                scale=1e3 / b)
    for m in methods:
        per[m]["peak_mib_batch1"] = _peak_memory(m, 1, level, str(device))
        readout[m] = per[m]
    flat_rot = torch.cat([so3.readout_flat(psi[i : i + 64], level, grid_wigner=grid_wigner)[0]
                          for i in range(0, args.images, 64)])
    hier_rot = so3.readout_hierarchical(psi, level, top_k=8)[0]
    bin_deg = so3.so3_healpix_resolution_deg(level)
    deg = lambda a, b: torch.rad2deg(so3.geodesic_distance(a, b))  # noqa: E731
    readout["agreement_within_one_bin"] = float((deg(flat_rot, hier_rot) <= bin_deg).float().mean())
    readout["identical_fraction"] = float((deg(flat_rot, hier_rot) < 1e-3).float().mean())
    readout["median_error_deg_flat"] = float(deg(flat_rot, truth).median())
    readout["median_error_deg_hierarchical"] = float(deg(hier_rot, truth).median())
    fc, hi = readout["flat_cached"], readout["hierarchical"]
    readout["speedup_hierarchical_vs_flat_cached_batch1"] = ratio(fc["ms_per_image_batch1"], hi["ms_per_image_batch1"])
    readout["speedup_hierarchical_vs_flat_cached_batch64"] = ratio(fc["ms_per_image_batch64"], hi["ms_per_image_batch64"])
    readout["memory_ratio_hierarchical_vs_flat_cached"] = hi["peak_mib_batch1"] / max(fc["peak_mib_batch1"], 1e-9)
    result["readout"] = readout
    readout["speedup_hierarchical_first_call_vs_flat_cached_batch1"] = ratio(
        fc["ms_per_image_batch1"], hi["first_call_ms_per_image_batch1"])
    result["goals"] = {
        "wigner_speedup_ge_20": result["wigner"]["speedup"] >= 20,
        "hierarchical_speedup_ge_200_batch1": readout["speedup_hierarchical_vs_flat_cached_batch1"] >= 200,
        "hierarchical_memory_le_10mib": hi["peak_mib_batch1"] <= 10,
        "agreement_ge_99pct": readout["agreement_within_one_bin"] >= 0.99,
    }
    return result


def format_report(r: dict) -> str:
    w, ro = r["wigner"], r["readout"]
    lines = [
        f"equipose.bench so3 — device {r['device']}, {r['torch_threads']} threads, L = {r['lmax']}; "
        f"median of {r['rounds']} interleaved rounds (min–max), speed-ups as ratios of medians",
        "",
        f"Flat Wigner-D, {w['rotations']} rotations (float32)",
        f"  ours   {fmt_range(w['ours_s'], '.3f', ' s'):<28}{w['ours_rotations_per_s']:12.0f} rotations/s",
        f"  e3nn   {fmt_range(w['e3nn_s'], '.3f', ' s'):<28}{w['e3nn_rotations_per_s']:12.0f} rotations/s",
        f"  speedup {w['speedup']:.1f}x   (max |ours - e3nn| = {w['max_abs_diff_float32']:.2e})",
        "",
        f"Readout to level {ro['level']} ({ro['grid_size']} rotations, "
        f"{so3.so3_healpix_resolution_deg(ro['level'])}°), noise std {ro['noise_std']}",
        f"  grid Wigner matrix: {ro['grid_wigner_mib']:.0f} MiB, built in {fmt_range(ro['grid_wigner_precompute_s'], '.2f', ' s')}",
        f"  {'method':<14}{'ms/img b=1':>26}{'ms/img b=64':>26}{'peak MiB b=1':>14}",
    ]
    for m in ("flat_cached", "flat_streamed", "hierarchical"):
        x = ro[m]
        lines.append(f"  {m:<14}{fmt_range(x['ms_per_image_batch1'], '.2f'):>26}{fmt_range(x['ms_per_image_batch64'], '.2f'):>26}"
                     f"{x['peak_mib_batch1']:14.1f}")
    lines += [
        f"  hierarchical vs flat_cached: {ro['speedup_hierarchical_vs_flat_cached_batch1']:.0f}x faster at batch 1, "
        f"{ro['speedup_hierarchical_vs_flat_cached_batch64']:.0f}x at batch 64, "
        f"{100 * ro['memory_ratio_hierarchical_vs_flat_cached']:.2f}% of its memory "
        f"({REPEAT} calls in a row a round; the first call after the flat readouts: "
        f"{fmt_range(ro['hierarchical']['first_call_ms_per_image_batch1'], '.2f', ' ms')}, "
        f"{ro['speedup_hierarchical_first_call_vs_flat_cached_batch1']:.0f}x)",
        f"  agreement within one bin: {100 * ro['agreement_within_one_bin']:.1f}% "
        f"(identical: {100 * ro['identical_fraction']:.1f}%) over {ro['images']} images",
        f"  median error vs truth: flat {ro['median_error_deg_flat']:.3f}°, "
        f"hierarchical {ro['median_error_deg_hierarchical']:.3f}°",
        "",
        "Goals: " + ", ".join(f"{k}={'yes' if v else 'NO'}" for k, v in r["goals"].items()),
    ]
    return "\n".join(lines)
