"""Model cost: backbone against everything after it (mapper, equivariant layers, head, loss).

Measured in one run on this machine, batch 8 at 224² for ResNet-50 and ResNet-18, paper
configuration otherwise (L = 6, C′ = 512, spherical mapper, grid ReLU at resolution 10, Wigner
head, MSE loss), in training mode:

- construction time of the backbone and of the rest;
- forward and forward+backward time per image of the backbone alone and of the rest alone
  (on detached backbone features), and of the full step; the rest's share of the step;
- parameters per part;
- the equivariance error of the paper's head (S2 conv → grid ReLU → SO(3) conv, float64)
  against the activation resolution, with the activation's forward time.

Every time is the median of ``--rounds`` interleaved rounds (backbone, rest and full step in
turn within each round), printed with the rounds' range; shares are ratios of medians
(:mod:`equipose.bench.timing`).
"""

from __future__ import annotations

import argparse
import math

import torch
from torch import nn

from equipose import so3
from equipose.nn import Backbone, EquivariantTrunk, PoseHead, SO3GridActivation, SphericalMapper, rotate_s2, rotate_so3
from equipose.nn.losses import WignerLoss

from .timing import add_rounds_argument, fmt_range, ratio, summarize, timed_rounds


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--batch", type=int, default=8)
    p.add_argument("--image-size", type=int, default=224)
    p.add_argument("--backbones", nargs="+", default=["resnet50", "resnet18"])
    add_rounds_argument(p)
    p.add_argument("--resolutions", nargs="+", type=int, default=[4, 6, 8, 10, 12, 16])


def _params(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def _measure(name: str, batch: int, size: int, rounds: int) -> dict:
    built: dict = {}

    def build_backbone():
        built["backbone"] = Backbone(name, image_size=size).train()

    def build_rest():  # after build_backbone in every round: its shapes
        bb = built["backbone"]
        built["rest"] = (nn.Conv2d(bb.out_channels, 512, 1), SphericalMapper(512, bb.feature_size, 6),
                         EquivariantTrunk(512, 6), PoseHead("wigner", 6), WignerLoss(6))

    construct = timed_rounds({"backbone": build_backbone, "rest": build_rest}, rounds, warmup=0)
    backbone = built["backbone"]
    reduce, mapper, trunk, head, loss = built["rest"]
    rest = nn.ModuleDict({"reduce": reduce, "mapper": mapper, "trunk": trunk, "head": head}).train()

    images = torch.randn(batch, 3, size, size)
    rot = so3.random_rotations(batch)

    def rest_forward(f):
        return loss(head(trunk(mapper(reduce(f)))), rot).loss

    with torch.no_grad():
        feats = backbone(images)
    with torch.no_grad():
        fwd = timed_rounds({"backbone": lambda: backbone(images), "rest": lambda: rest_forward(feats)}, rounds)
    grad_out = torch.randn_like(feats)

    def step_backbone():
        backbone(images).backward(grad_out)

    def step_rest():
        rest_forward(feats.detach().requires_grad_()).backward()

    def step_full():
        rest_forward(backbone(images)).backward()

    step = timed_rounds({"backbone": step_backbone, "rest": step_rest, "full": step_full}, rounds)
    per_image = lambda d: {k: summarize(v["rounds"], scale=1e3 / batch) for k, v in d.items()}  # noqa: E731
    return {
        "backbone": name,
        "batch": batch,
        "image_size": size,
        "feature_size": list(backbone.feature_size),
        "construct_s": construct,
        "params": {"backbone": _params(backbone), "reduce": _params(reduce), "mapper": _params(mapper),
                   "trunk": _params(trunk), "head": _params(head)},
        "forward_ms_per_image": per_image(fwd),
        "train_step_ms_per_image": per_image(step),
        "rest_share_of_step": ratio(step["rest"], step["full"]),
    }


def _equivariance_error(resolution: int, rounds: int, seed: int = 0) -> dict:
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    trunk = EquivariantTrunk(64, 6, hidden=8, activation="grid_relu", activation_resolution=resolution).double()
    x = torch.randn(8, 64, 49, dtype=torch.float64, generator=gen)
    errors = []
    with torch.no_grad():
        y = trunk(x)
        for _ in range(4):
            g = so3.random_rotations((), dtype=torch.float64, generator=gen)
            errors.append(((trunk(rotate_s2(x, g)) - rotate_so3(y, g)).norm() / y.norm()).item())
        z = trunk.s2_conv(x).float()
        act = trunk.activation.float()
        flat = SO3GridActivation(6, resolution, transform="flat")  # the reference: one (M, grid) matrix each way
        t = timed_rounds({"activation": lambda: act(z), "flat": lambda: flat(z)}, rounds)
    return {"resolution": resolution, "grid_points": math.prod(act.grid_shape),
            "relative_error": sum(errors) / len(errors), "activation_ms_batch8": summarize(t["activation"]["rounds"], scale=1e3),
            "flat_ms_batch8": summarize(t["flat"]["rounds"], scale=1e3), "speedup_over_flat": ratio(t["flat"], t["activation"])}


def run(args: argparse.Namespace) -> dict:
    torch.manual_seed(0)
    result = {"torch_threads": torch.get_num_threads(),
              "rounds": args.rounds,
              "models": [_measure(b, args.batch, args.image_size, args.rounds) for b in args.backbones],
              "activation_resolution": [_equivariance_error(r, args.rounds) for r in args.resolutions]}
    default = next((r for r in result["activation_resolution"] if r["resolution"] == 10), None)
    r50 = next((m for m in result["models"] if m["backbone"] == "resnet50"), None)
    result["goals"] = {
        "rest_le_15pct_of_step_resnet50": None if r50 is None else r50["rest_share_of_step"] <= 0.15,
        "rest_constructs_le_1s": all(m["construct_s"]["rest"]["median"] <= 1.0 for m in result["models"]),
        "default_resolution_error_le_5e-3": None if default is None else default["relative_error"] <= 5e-3,
    }
    return result


def format_report(r: dict) -> str:
    lines = [f"equipose.bench model — CPU, {r['torch_threads']} threads; median of {r['rounds']} interleaved rounds (min–max)", ""]
    for m in r["models"]:
        f, s, p, c = m["forward_ms_per_image"], m["train_step_ms_per_image"], m["params"], m["construct_s"]
        lines += [
            f"{m['backbone']} at {m['image_size']}² (feature map {m['feature_size'][0]}×{m['feature_size'][1]}), batch {m['batch']}",
            f"  construct: backbone {fmt_range(c['backbone'], '.2f', ' s')}, rest {fmt_range(c['rest'], '.2f', ' s')}",
            f"  forward ms/image:       backbone {fmt_range(f['backbone']):>22}   rest {fmt_range(f['rest']):>20}",
            f"  fwd+bwd ms/image:       backbone {fmt_range(s['backbone']):>22}   rest {fmt_range(s['rest']):>20}   "
            f"full step {fmt_range(s['full']):>22}",
            f"  rest share of the training step: {100 * m['rest_share_of_step']:.1f}%",
            "  parameters: " + ", ".join(f"{k} {v:,}" for k, v in p.items()),
            "",
        ]
    lines.append("Equivariance error of the head (grid ReLU) against the activation resolution")
    lines.append(f"  {'resolution':>10}{'grid points':>13}{'rel. error':>12}{'ms (b=8)':>22}{'flat ms (b=8)':>22}{'ratio':>8}")
    for a in r["activation_resolution"]:
        lines.append(f"  {a['resolution']:>10}{a['grid_points']:>13}{a['relative_error']:>12.2e}"
                     f"{fmt_range(a['activation_ms_batch8']):>22}{fmt_range(a['flat_ms_batch8']):>22}{a['speedup_over_flat']:>7.1f}×")
    lines += ["", "Goals: " + ", ".join(f"{k}={'yes' if v else ('n/a' if v is None else 'NO')}" for k, v in r["goals"].items())]
    return "\n".join(lines)
