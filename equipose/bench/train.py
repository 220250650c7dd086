"""Training-step profile: the time of each part of one training step, and its share.

``python -m equipose.bench train [--experiment demo] [--override KEY=VALUE ...] [--json]`` composes
``conf/train.yaml`` as ``train.py`` would (``--experiment none`` and ``--override
model/backbone=resnet50 image_size=224 batch_size=8`` for the paper's configuration), builds the
platform's ``PoseModule`` and times, per step: data loading (the configured DataLoader on the
rendered or released training set, when it is on disk; JPEG/LMDB decoding or the prepared cache
as configured), backbone, 1×1 reduction, spherical mapper, S² convolution, SO(3) activation,
SO(3) convolution, head, loss, backward and optimizer step. Forward parts are timed one after
the other on the step's own tensors, so each step is one interleaved round of all the parts:
each part's median over ``--rounds`` steps (after one warm-up) is reported with the steps'
range and its share of the sum of the medians. ``--seconds`` adds whole training steps on
synthetic batches, in ``--rounds`` spells of equal length: images/s is their median, with the
range (:mod:`equipose.bench.timing`).

Against the arithmetic limit: each part's floating-point operations (counted once, on the last
step, by :class:`torch.utils.flop_counter.FlopCounterMode`; backward's from its own pass, its
convolutions as twice their forward operations — the counter charges a depthwise convolution's
backward as a dense one's) beside
the machine's measured matrix-product rate (``--matmul-size`` square float32 products at the
configured threads, the median of several): the part's achieved GFLOP/s and that as a share of
the rate, so that a part far below it is overhead, not arithmetic. With data on disk,
``--val-batches`` times a validation pass too (the module's forward and readout over that many
validation batches, ms per batch). ``--backbone-ops N`` lists the backbone's forward and
backward by ATen operator (torch.profiler's self time per pass, the N costliest).

``--baseline`` then times whole training steps, data included, of the configured module against
the same weights on the reference paths — the flat SO(3) activation (one (M, grid) matrix each
way), the optimizer's unfused step where the configuration fuses it, EfficientNet-Lite0's padding
modules before its stride-1 convolutions (the package's; equipose pads inside the kernel) and,
where the configuration
holds its images in memory, images decoded per item by worker processes — in ``--rounds`` interleaved rounds of ``--steps-per-round`` steps; it prints
each one's ms per step, the speed-up (ratio of the medians), and how closely the two modules'
outputs agree on one batch before training. The same rounds time the configured backbone's
forward and backward alone on the same batches: the reference step over it bounds the speed-up
of any change after the backbone (``backbone_bound``).
"""

from __future__ import annotations

import argparse
import functools
import os
import time

import torch

from .timing import fmt_range, interleave, ratio, sample_load, summarize

__all__ = ["add_arguments", "run", "format_report", "matmul_rate", "backbone_ops", "PARTS"]

PARTS = ("data", "backbone", "reduce", "mapper", "s2_conv", "activation", "so3_conv", "head", "loss", "backward", "optimizer")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--experiment", default="demo", help="experiment config (none: the defaults)")
    p.add_argument("--override", nargs="*", default=[], help="more Hydra overrides, e.g. image_size=224")
    p.add_argument("--rounds", "--steps", dest="rounds", type=int, default=5,
                   help="timed training steps of the profile (each one round of all parts; default: %(default)s)")
    p.add_argument("--threads", type=int, default=None, help="torch intra-op threads (default: torch's)")
    p.add_argument("--device", default="cpu", help="cpu or cuda (synchronised around every part)")
    p.add_argument("--seconds", type=float, default=None,
                   help="after the profile, train for this long on synthetic batches and report the throughput")
    p.add_argument("--matmul-size", type=int, default=1024, help="side of the square products that measure the rate")
    p.add_argument("--val-batches", type=int, default=0, help="with data on disk: time a validation pass over this many batches")
    p.add_argument("--baseline", action="store_true",
                   help="also time whole training steps (data included) of this configuration against the same network "
                        "on the reference paths — the flat SO(3) activation, images decoded per item by worker "
                        "processes — in interleaved rounds, with the ratio and the outputs' agreement")
    p.add_argument("--steps-per-round", type=int, default=20, help="--baseline: whole steps per candidate and round")
    p.add_argument("--backbone-ops", type=int, default=0, metavar="N",
                   help="also profile the backbone's forward and backward by operator (torch.profiler, its self "
                        "time) and print the N costliest (default: off)")


def matmul_rate(size: int = 1024, repeats: int = 7, device="cpu") -> float:
    """The machine's float32 matrix-product rate, GFLOP/s: the median over ``repeats`` timed
    products of two ``size`` × ``size`` matrices (2·size³ operations each) at torch's threads."""
    a, b = torch.randn(size, size, device=device), torch.randn(size, size, device=device)
    a @ b  # warm-up
    rates = []
    for _ in range(repeats):
        _, t = _timed(lambda: a @ b)
        rates.append(2 * size**3 / t / 1e9)
    return sorted(rates)[len(rates) // 2]


def _flops(fn, counts: dict | None = None) -> tuple[object, int]:
    """``fn()`` and its floating-point operations; ``counts`` gathers them per aten operator."""
    from torch.utils.flop_counter import FlopCounterMode

    with FlopCounterMode(display=False) as counter:
        out = fn()
    if counts is not None:
        for op, n in counter.get_flop_counts().get("Global", {}).items():
            counts[str(op)] = counts.get(str(op), 0) + int(n)
    return out, int(counter.get_total_flops())


def _compose(experiment: str, overrides: list[str]):
    from equipose.platform.compose import compose_cfg

    extra = [] if experiment in ("none", "", None) else [f"experiment={experiment}"]
    return compose_cfg([*extra, *overrides])


_SYNC = {"cuda": False}


def _timed(fn):
    if _SYNC["cuda"]:
        torch.cuda.synchronize()
    t0 = time.perf_counter()
    out = fn()
    if _SYNC["cuda"]:
        torch.cuda.synchronize()
    return out, time.perf_counter() - t0


def run(args: argparse.Namespace) -> dict:
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from equipose import so3
    from equipose.data.label_frame import label_to_network

    if args.rounds < 1:
        raise ValueError(f"--rounds must be at least 1 (got {args.rounds}).")
    if args.threads:
        torch.set_num_threads(args.threads)
    device = torch.device(getattr(args, "device", "cpu"))
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError("--device cuda: no CUDA device is visible here (torch.cuda.is_available() is False).")
    _SYNC["cuda"] = device.type == "cuda"
    cfg = _compose(args.experiment, args.override)
    names = cfg.dataset.class_names if cfg.dataset.class_names != "auto" else ["object"]
    module = instantiate(cfg.module, class_names=list(names), _convert_="all").train().to(device)
    optimizer = module.configure_optimizers()
    optimizer = optimizer["optimizer"] if isinstance(optimizer, dict) else optimizer
    batch_size, size = int(cfg.batch_size), int(cfg.image_size)
    loader = None
    root = OmegaConf.select(cfg, "dataset.datamodule.root")
    if root and os.path.isdir(root):
        dm = instantiate(cfg.dataset.datamodule)
        dm.setup("fit")
        loader = iter(dm.train_dataloader())
    m = module.model
    times = {p: [] for p in PARTS}
    flops: dict = {}
    for step in range(args.rounds + 1):
        count = step == args.rounds  # the operations of each part, once (the counter's own cost stays out of the times)
        if loader is not None:
            batch, t = _timed(lambda: next(loader))
        else:
            gen = torch.Generator().manual_seed(step)
            batch, t = {"img": torch.rand(batch_size, 1, size, size, generator=gen),
                        "rot": so3.random_rotations(batch_size, generator=gen),
                        "cls": torch.zeros(batch_size, dtype=torch.long)}, float("nan")
        parts = {"data": t}
        batch = {k: v.to(device) if torch.is_tensor(v) else v for k, v in batch.items()}
        fmap, parts["backbone"] = _timed(lambda: m.backbone(batch["img"]))
        reduced, parts["reduce"] = _timed(lambda: m.reduce(fmap))
        if m.is_density:  # the peers' heads take the reduced map: no mapper or trunk
            x = reduced
            parts["mapper"] = parts["s2_conv"] = parts["activation"] = parts["so3_conv"] = 0.0
        else:
            coeffs, parts["mapper"] = _timed(lambda: m.mapper(reduced))
            if hasattr(m.trunk, "s2_conv"):
                x, parts["s2_conv"] = _timed(lambda: m.trunk.s2_conv(coeffs))
                x, parts["activation"] = _timed(lambda: m.trunk.activation(x))
                x, parts["so3_conv"] = _timed(lambda: m.trunk.so3_conv(x)[:, 0])
            else:  # the non-equivariant ablation: one part
                x, parts["s2_conv"] = _timed(lambda: m.trunk(coeffs))
                parts["activation"] = parts["so3_conv"] = 0.0
        raw, parts["head"] = _timed(lambda: m.head(x))
        labels = batch.get("rot_equiv", batch["rot"])
        out, parts["loss"] = _timed(lambda: module.loss(raw, label_to_network(labels)))
        optimizer.zero_grad(set_to_none=True)
        _, parts["backward"] = _timed(lambda: out.loss.backward())
        _, parts["optimizer"] = _timed(optimizer.step)
        if step:  # the first step warms up (allocations, lazy tables)
            for k, v in parts.items():
                times[k].append(v)
            sample_load()
        if count:
            flops = _part_flops(module, batch, optimizer)
    throughput = None
    if getattr(args, "seconds", None):
        throughput = _throughput(module, optimizer, batch_size, size, batch["img"].shape[1], device, float(args.seconds),
                                 args.rounds)
    # data is NaN without data on disk: no figure then
    seconds = {k: None if any(x != x for x in v) else summarize(v) for k, v in times.items()}
    measured = {k: v["median"] for k, v in seconds.items() if v is not None}
    total = sum(measured.values())
    rate = matmul_rate(getattr(args, "matmul_size", 1024), device=device)
    limit = {k: {"gflop": f / 1e9, "gflop_per_s": f / 1e9 / measured[k] if measured.get(k) else None,
                 "share_of_rate": f / 1e9 / measured[k] / rate if measured.get(k) else None}
             for k, f in flops.items()}
    validation = None
    if loader is not None and getattr(args, "val_batches", 0):
        validation = _validation_pass(module, dm, int(args.val_batches), device)
    baseline = _against_baseline(cfg, args, device) if getattr(args, "baseline", False) else None
    ops = backbone_ops(m.backbone, batch["img"], top=args.backbone_ops) if getattr(args, "backbone_ops", 0) else None
    return {"baseline": baseline, "backbone_ops": ops, "matmul_gflop_per_s": rate, "limit": limit, "validation": validation, "experiment": args.experiment, "overrides": list(args.override), "backbone": cfg.model.backbone,
            "backbone_stages": int(cfg.model.backbone_stages), "image_size": size, "batch_size": batch_size,
            "threads": torch.get_num_threads(), "rounds": args.rounds, "data_on_disk": loader is not None,
            "seconds": seconds, "share": {k: v / total for k, v in measured.items()}, "step_seconds": total,
            "images_per_second": batch_size / total, "device": str(device), "throughput": throughput}


def _backbone_pass(backbone, images: torch.Tensor) -> None:
    """One forward and backward of ``backbone`` alone on ``images`` (the sum of its feature map as
    the loss): the backbone's share of a training step, as ``backbone_ops`` profiles it and
    ``--baseline`` times it."""
    backbone.zero_grad(set_to_none=True)
    backbone(images).sum().backward()


def backbone_ops(backbone, images: torch.Tensor, top: int = 10, steps: int = 10) -> dict:
    """The backbone's forward and backward by operator: torch.profiler's self CPU time of each
    ATen operator over ``steps`` passes (after two untimed ones), per pass.

    Parameters
    ----------
    backbone : torch.nn.Module
        In training mode (batch norm on batch statistics, as in a training step).
    images : torch.Tensor
        (B, C, H, W), one batch.
    top : int
        How many operators to list, costliest first; the rest are summed as ``other``.

    Returns
    -------
    dict
        ``ops``: a list of ``{"op", "calls", "seconds", "share"}`` per pass; ``profiled_seconds``
        the sum over every operator (the profiler's own overhead is in it: at one thread it can
        add a third to the pass); ``pass_seconds`` the median of ``steps`` unprofiled passes.
    """
    from torch.profiler import ProfilerActivity, profile

    def one_pass():
        _backbone_pass(backbone, images)

    for _ in range(2):
        one_pass()
    plain = [_timed(one_pass)[1] for _ in range(steps)]
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(steps):
            one_pass()
    rows = sorted(((e.key, e.count / steps, e.self_cpu_time_total / 1e6 / steps) for e in prof.key_averages()
                   if e.self_cpu_time_total > 0), key=lambda r: -r[2])
    total = sum(r[2] for r in rows)
    listed = [{"op": k, "calls": c, "seconds": t, "share": t / total} for k, c, t in rows[:top]]
    rest = sum(r[2] for r in rows[top:])
    if rest:
        listed.append({"op": "other", "calls": sum(r[1] for r in rows[top:]), "seconds": rest, "share": rest / total})
    return {"ops": listed, "profiled_seconds": total, "pass_seconds": summarize(plain)["median"], "steps": steps}


def _part_flops(module, batch, optimizer) -> dict:
    """Floating-point operations of each forward part, of the backward pass and of the optimizer
    step, on ``batch`` (one more training step, counted)."""
    from equipose.data.label_frame import label_to_network

    m, out, forward_ops, backward_ops = module.model, {}, {}, {}
    fmap, out["backbone"] = _flops(lambda: m.backbone(batch["img"]), forward_ops)
    reduced, out["reduce"] = _flops(lambda: m.reduce(fmap), forward_ops)
    x = reduced
    if not m.is_density:
        coeffs, out["mapper"] = _flops(lambda: m.mapper(reduced))
        if hasattr(m.trunk, "s2_conv"):
            x, out["s2_conv"] = _flops(lambda: m.trunk.s2_conv(coeffs))
            x, out["activation"] = _flops(lambda: m.trunk.activation(x))
            x, out["so3_conv"] = _flops(lambda: m.trunk.so3_conv(x)[:, 0])
        else:
            x, out["s2_conv"] = _flops(lambda: m.trunk(coeffs))
    raw, out["head"] = _flops(lambda: m.head(x))
    loss, out["loss"] = _flops(lambda: module.loss(raw, label_to_network(batch.get("rot_equiv", batch["rot"]))))
    optimizer.zero_grad(set_to_none=True)
    _, out["backward"] = _flops(lambda: loss.loss.backward(), backward_ops)
    # torch's counter charges a grouped (depthwise) convolution's backward as if it were dense, ~20×
    # over for EfficientNet's: a convolution's backward is taken as its gradients of input and
    # weight, each one forward convolution's operations
    conv_backward = backward_ops.get("aten.convolution_backward", 0)
    if conv_backward:
        out["backward"] += 2 * forward_ops.get("aten.convolution", 0) - conv_backward
    _, out["optimizer"] = _flops(optimizer.step)
    return out


def _reference_paths(module) -> list[str]:
    """Put ``module`` on the reference paths in place; the names of what was changed."""
    from equipose.nn import SO3GridActivation

    changed = []
    trunk = getattr(module.model, "trunk", None)
    act = getattr(trunk, "activation", None)
    if isinstance(act, SO3GridActivation) and act.transform != "flat":
        trunk.activation = SO3GridActivation(act.lmax, act.resolution, transform="flat").to(next(module.parameters()).device)
        changed.append("activation: flat Wigner matrix")
    from equipose.nn.efficientnet_lite import unfold_symmetric_padding

    if unfold_symmetric_padding(module.model):
        changed.append("EfficientNet-Lite0: the package's ZeroPad2d before each stride-1 convolution")
    factory = getattr(module, "optimizer_factory", None)
    if isinstance(factory, functools.partial) and factory.keywords.get("fused"):
        module.optimizer_factory = functools.partial(factory.func, *factory.args, **{**factory.keywords, "fused": False})
        changed.append("optimizer: unfused (torch's default)")
    return changed


def _against_baseline(cfg, args, device) -> dict:
    """Whole training steps (next batch, forward, loss, backward, optimizer) of the configured
    module and of the same weights on the reference paths, ``--rounds`` interleaved rounds of
    ``--steps-per-round`` steps each; each one's ms per step (median, range) and their ratio.
    Before training, both modules' outputs on one batch are compared (max |difference|)."""
    from hydra.utils import instantiate
    from omegaconf import OmegaConf

    from equipose import so3
    from equipose.data.label_frame import label_to_network

    names = cfg.dataset.class_names if cfg.dataset.class_names != "auto" else ["object"]
    torch.manual_seed(0)
    ours = instantiate(cfg.module, class_names=list(names), _convert_="all").train().to(device)
    base = instantiate(cfg.module, class_names=list(names), _convert_="all").train().to(device)
    base.load_state_dict(ours.state_dict())
    changed = _reference_paths(base)
    root = OmegaConf.select(cfg, "dataset.datamodule.root")
    on_disk = bool(root and os.path.isdir(root))
    batch_size, size = int(cfg.batch_size), int(cfg.image_size)

    def batches(in_memory: bool):
        if not on_disk:
            gen = torch.Generator().manual_seed(0)
            while True:
                yield {"img": torch.rand(batch_size, 1, size, size, generator=gen),
                       "rot": so3.random_rotations(batch_size, generator=gen), "cls": torch.zeros(batch_size, dtype=torch.long)}
        reference = {"in_memory": False} if not in_memory and "in_memory" in cfg.dataset.datamodule else {}
        dm = instantiate(cfg.dataset.datamodule, **reference)
        dm.setup("fit")
        while True:
            yield from dm.train_dataloader()

    memory = bool(OmegaConf.select(cfg, "dataset.datamodule.in_memory", default=False))
    if on_disk and memory:
        changed.append("data: decoded per item by dataset.datamodule.num_workers worker processes")
    feeds = {"ours": batches(memory), "baseline": batches(False)}
    first = next(feeds["baseline"])
    with torch.no_grad():
        x = first["img"].to(device)
        cls = first["cls"].to(device)
        a, b = ours.eval()(x, cls), base.eval()(x, cls)
        agreement = {"max_abs_difference": float((a - b).abs().max()), "max_abs_output": float(b.abs().max())}
    ours.train(), base.train()
    optimizers = {}
    for name, module in (("ours", ours), ("baseline", base)):
        opt = module.configure_optimizers()
        optimizers[name] = opt["optimizer"] if isinstance(opt, dict) else opt
    modules = {"ours": ours, "baseline": base}

    def steps(name: str, n: int) -> float:
        module, opt, feed = modules[name], optimizers[name], feeds[name]
        t0 = time.perf_counter()
        for _ in range(n):
            batch = next(feed)
            out = module.loss(module(batch["img"].to(device), batch["cls"].to(device)),
                              label_to_network(batch.get("rot_equiv", batch["rot"])).to(device))
            opt.zero_grad(set_to_none=True)
            out.loss.backward()
            opt.step()
        if _SYNC["cuda"]:
            torch.cuda.synchronize()
        return (time.perf_counter() - t0) / n

    feeds["backbone"] = batches(memory)

    def backbone_steps(n: int) -> float:
        """The configured backbone's forward and backward alone (a sum of its map as the loss) on
        the same batches: what a step costs with everything after the backbone free."""
        backbone, feed = ours.model.backbone, feeds["backbone"]
        t0 = time.perf_counter()
        for _ in range(n):
            _backbone_pass(backbone, next(feed)["img"].to(device))
        if _SYNC["cuda"]:
            torch.cuda.synchronize()
        return (time.perf_counter() - t0) / n

    timed = {**{name: (lambda n, name=name: steps(name, n)) for name in modules}, "backbone": backbone_steps}
    for fn in timed.values():  # warm-up: allocations, lazy tables, the workers' start
        fn(3)
    per = max(1, int(getattr(args, "steps_per_round", 20)))
    raw = interleave({name: (lambda fn=fn: fn(per)) for name, fn in timed.items()}, args.rounds)
    times = {name: summarize(v) for name, v in raw.items()}
    backbone = times.pop("backbone")
    return {"reference_paths": changed, "data_on_disk": on_disk, "steps_per_round": per, "seconds_per_step": times,
            "speedup": ratio(times["baseline"], times["ours"]), "outputs": agreement,
            "backbone_seconds_per_step": backbone, "backbone_bound": ratio(times["baseline"], backbone)}


def _validation_pass(module, datamodule, batches: int, device) -> dict:
    """ms per validation batch of the module's forward and readout (no metrics, no logging), over
    ``batches`` batches of the validation loader, after one warm-up batch."""
    module.eval()
    times = []
    with torch.no_grad():
        for i, batch in enumerate(datamodule.val_dataloader()):
            if i > batches:
                break
            batch = {k: v.to(device) if torch.is_tensor(v) else v for k, v in batch.items()}
            _, t = _timed(lambda: module.predict_rotations(module(batch["img"], batch["cls"]).float()))
            if i:
                times.append(t)
    module.train()
    return {"batches": len(times), "seconds_per_batch": summarize(times) if times else None}


def _throughput(module, optimizer, batch_size: int, size: int, channels: int, device, seconds: float,
                rounds: int = 1) -> dict:
    """Whole training steps (forward, loss, backward, optimizer) on synthetic batches for
    ``seconds`` in all, in ``rounds`` spells of ``seconds / rounds`` each (after one warm-up
    step): steps, images, seconds, and images/s as the spells' summary (median, range)."""
    from equipose import so3
    from equipose.data.label_frame import label_to_network

    gen = torch.Generator().manual_seed(0)
    x = torch.rand(batch_size, channels, size, size, generator=gen).to(device)
    rot = label_to_network(so3.random_rotations(batch_size, generator=gen)).to(device)

    def step():
        out = module.loss(module(x, torch.zeros(batch_size, dtype=torch.long, device=device)), rot)
        optimizer.zero_grad(set_to_none=True)
        out.loss.backward()
        optimizer.step()

    def spell() -> tuple[int, float]:
        if _SYNC["cuda"]:
            torch.cuda.synchronize()
        t0, steps = time.perf_counter(), 0
        while time.perf_counter() - t0 < seconds / rounds:
            step()
            steps += 1
        if _SYNC["cuda"]:
            torch.cuda.synchronize()
        return steps, time.perf_counter() - t0

    step()
    spells = interleave({"steps": spell}, rounds)["steps"]
    steps, elapsed = sum(n for n, _ in spells), sum(t for _, t in spells)
    return {"seconds": elapsed, "steps": steps, "images": steps * batch_size,
            "images_per_second": summarize([n * batch_size / t for n, t in spells])}


def format_report(r: dict) -> str:
    lines = [f"equipose.bench train — experiment {r['experiment']} {' '.join(r['overrides'])}: {r['backbone']} "
             f"(stages {r['backbone_stages']}) at {r['image_size']}², batch {r['batch_size']}, {r['threads']} threads, "
             f"median of {r['rounds']} steps (min–max)",
             f"  {'part':<12}{'ms/step':>26}{'share':>9}"]
    for k in PARTS:
        v = r["seconds"][k]
        if v is None:
            lines.append(f"  {k:<12}{'—':>26}{'':>9}   (no data on disk: synthetic batches)")
            continue
        ms = summarize(v["rounds"], scale=1e3)
        lim = (r.get("limit") or {}).get(k)
        extra = (f"{lim['gflop']:>9.3f} GFLOP {lim['gflop_per_s']:>7.1f} GFLOP/s {100 * lim['share_of_rate']:>5.1f}% of the rate"
                 if lim and lim.get("gflop_per_s") else "")
        lines.append(f"  {k:<12}{fmt_range(ms):>26}{100 * r['share'][k]:>8.1f}%  {extra}")
    lines.append(f"  {'step':<12}{1e3 * r['step_seconds']:>26.1f}    {r['images_per_second']:.1f} images/s (sum of the medians)")
    if r.get("matmul_gflop_per_s"):
        total = sum(v["gflop"] for v in r.get("limit", {}).values())
        lines.append(f"  the step's {total:.2f} GFLOP at the machine's matmul rate ({r['matmul_gflop_per_s']:.1f} GFLOP/s) "
                     f"would take {1e3 * total / r['matmul_gflop_per_s']:.1f} ms")
    if r.get("validation") and r["validation"].get("seconds_per_batch"):
        v = r["validation"]
        lines.append(f"  validation: {fmt_range(summarize(v['seconds_per_batch']['rounds'], scale=1e3))} ms a batch "
                     f"(forward and readout, {v['batches']} batches)")
    if r.get("baseline"):
        b = r["baseline"]
        t = b["seconds_per_step"]
        lines.append(f"  whole steps against the reference paths ({'; '.join(b['reference_paths']) or 'none differ'}), "
                     f"{len(t['ours']['rounds'])} interleaved rounds of {b['steps_per_round']} steps"
                     f"{'' if b['data_on_disk'] else ' on synthetic batches'}:")
        for name in ("baseline", "ours"):
            lines.append(f"    {name:<10}{fmt_range(summarize(t[name]['rounds'], scale=1e3)):>26} ms/step")
        lines.append(f"    speed-up {b['speedup']:.2f}× (ratio of the medians); outputs on one batch agree to "
                     f"{b['outputs']['max_abs_difference']:.1e} (largest |output| {b['outputs']['max_abs_output']:.2f})")
        if b.get("backbone_seconds_per_step"):
            lines.append(f"    the backbone's forward and backward alone, same batches and rounds: "
                         f"{fmt_range(summarize(b['backbone_seconds_per_step']['rounds'], scale=1e3))} ms/step — "
                         f"with the backbone as it is, no step can be more than {b['backbone_bound']:.2f}× faster "
                         f"than the reference paths' step")
    if r.get("backbone_ops"):
        o = r["backbone_ops"]
        lines.append(f"  the backbone's forward and backward by operator (torch.profiler self time, {o['steps']} passes; "
                     f"{1e3 * o['pass_seconds']:.1f} ms a pass unprofiled, {1e3 * o['profiled_seconds']:.1f} ms profiled):")
        for op in o["ops"]:
            lines.append(f"    {op['op']:<40}{op['calls']:>7.0f} calls {1e3 * op['seconds']:>8.2f} ms {100 * op['share']:>6.1f}%")
    if r.get("throughput"):
        t = r["throughput"]
        lines.append(f"  whole steps for {t['seconds']:.0f} s: {t['steps']} steps, "
                     f"{fmt_range(t['images_per_second'], '.1f', ' images/s')} over {len(t['images_per_second']['rounds'])} spells")
    return "\n".join(lines)
