"""Procedural CAD-like meshes of the ten ModelNet10 classes (``modelnet10-synth``).

Each class is a parametric assembly of trimesh boxes and cylinders united by manifold3d
booleans (watertight); proportions, leg counts, backs, arms, drawers and so on are drawn per
instance from a ``numpy.random.Generator``, so every (class, seed) gives a distinct model.
Models are in the canonical ModelNet pose: **+z up** (the "height" axis), front towards −y.

Two versions of the models (``version``; ``models_version`` of the render job): **1**, the
first, and **2**, which gives the three classes whose version-1 models are near-symmetric under a
half turn the parts that tell the two sides apart in real furniture, large enough to be seen at
64²: desks a modesty panel across the back, monitors always a rear housing and a base that reaches
forward, sofas feet and seat cushions. Every other class, and every random draw of version 1, is
unchanged (version 2 draws its parts after all of version 1's), so a version-1 model is the same
mesh as before the versions existed.
"""

from __future__ import annotations

import numpy as np
import trimesh

__all__ = ["make_model", "SYNTH_CLASSES", "MODEL_VERSIONS"]

MODEL_VERSIONS = (1, 2)


def _box(size, centre):
    return trimesh.creation.box(extents=size).apply_translation(centre)


def _cyl(radius, height, centre, sections=24):
    return trimesh.creation.cylinder(radius=radius, height=height, sections=sections).apply_translation(centre)


def _legs(rng, w, d, h, thick, round_legs, inset=0.0):
    parts = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            cx, cy = sx * (w / 2 - thick / 2 - inset), sy * (d / 2 - thick / 2 - inset)
            if round_legs:
                parts.append(_cyl(thick / 2, h, (cx, cy, h / 2)))
            else:
                parts.append(_box((thick, thick, h), (cx, cy, h / 2)))
    return parts


def _bathtub(rng, version):
    w, d, h = rng.uniform(1.4, 2.0), rng.uniform(0.6, 0.9), rng.uniform(0.45, 0.65)
    wall = rng.uniform(0.05, 0.1)
    outer = _box((w, d, h), (0, 0, h / 2))
    inner = _box((w - 2 * wall, d - 2 * wall, h), (0, 0, h / 2 + wall))
    tub = trimesh.boolean.difference([outer, inner], engine="manifold")
    parts = [tub]
    if rng.random() < 0.5:  # feet
        parts = [p.apply_translation((0, 0, 0.1)) for p in parts] + _legs(rng, w * 0.9, d * 0.9, 0.12, 0.08, True)
    return parts


def _bed(rng, version):
    w, d, h = rng.uniform(1.0, 1.8), rng.uniform(1.8, 2.2), rng.uniform(0.25, 0.4)
    leg = rng.uniform(0.1, 0.25)
    parts = [_box((w, d, h), (0, 0, leg + h / 2))] + _legs(rng, w, d, leg, 0.08, rng.random() < 0.5)
    head_h = rng.uniform(0.5, 1.0)
    parts.append(_box((w, 0.08, head_h), (0, d / 2 - 0.04, head_h / 2)))
    if rng.random() < 0.6:
        foot_h = rng.uniform(0.3, head_h * 0.8)
        parts.append(_box((w, 0.08, foot_h), (0, -d / 2 + 0.04, foot_h / 2)))
    return parts


def _chair(rng, version):
    w, d = rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6)
    seat_h, t = rng.uniform(0.4, 0.5), rng.uniform(0.04, 0.08)
    parts = [_box((w, d, t), (0, 0, seat_h))] + _legs(rng, w, d, seat_h - t / 2, rng.uniform(0.03, 0.06), rng.random() < 0.4)
    back_h = rng.uniform(0.4, 0.7)
    parts.append(_box((w, t, back_h), (0, d / 2 - t / 2, seat_h + back_h / 2)))
    if rng.random() < 0.35:  # armrests
        for s in (-1, 1):
            parts.append(_box((0.05, d, 0.05), (s * (w / 2 - 0.025), 0, seat_h + 0.22)))
            parts.append(_box((0.04, 0.04, 0.22), (s * (w / 2 - 0.025), -d / 2 + 0.04, seat_h + 0.11)))
    return parts


def _desk(rng, version):
    w, d, h = rng.uniform(1.0, 1.6), rng.uniform(0.5, 0.8), rng.uniform(0.7, 0.78)
    t = rng.uniform(0.03, 0.06)
    parts = [_box((w, d, t), (0, 0, h - t / 2))]
    if rng.random() < 0.5:
        parts += _legs(rng, w, d, h - t, 0.05, False)
    else:  # side panels
        for s in (-1, 1):
            parts.append(_box((0.04, d, h - t), (s * (w / 2 - 0.02), 0, (h - t) / 2)))
    side = rng.choice([-1, 1])
    dw = rng.uniform(0.3, 0.45)
    n = int(rng.integers(1, 4))
    block_h = (h - t) * rng.uniform(0.5, 1.0)
    parts.append(_box((dw, d * 0.9, block_h), (side * (w / 2 - dw / 2 - 0.04), 0, h - t - block_h / 2)))
    for k in range(n):
        z = h - t - (k + 0.5) * block_h / n
        parts.append(_box((dw * 0.8, 0.02, block_h / n * 0.7), (side * (w / 2 - dw / 2 - 0.04), -d * 0.45 - 0.01, z)))
    if version >= 2:  # a modesty panel across the back, under the top: the knee space is open at the front only
        panel_h = (h - t) * rng.uniform(0.45, 0.65)
        parts.append(_box((w - 0.1, 0.03, panel_h), (0, d / 2 - 0.06, h - t - panel_h / 2)))
    return parts


def _dresser(rng, version):
    w, d, h = rng.uniform(0.8, 1.5), rng.uniform(0.4, 0.6), rng.uniform(0.8, 1.4)
    parts = [_box((w, d, h), (0, 0, h / 2 + 0.06))] + _legs(rng, w, d, 0.06, 0.06, False)
    cols, rows = int(rng.integers(1, 3)), int(rng.integers(3, 6))
    for c in range(cols):
        for r in range(rows):
            cx = -w / 2 + (c + 0.5) * w / cols
            cz = 0.06 + (r + 0.5) * h / rows
            parts.append(_box((w / cols * 0.85, 0.03, h / rows * 0.75), (cx, -d / 2 - 0.015, cz)))
            parts.append(_cyl(0.015, 0.05, (cx, -d / 2 - 0.05, cz), sections=8).apply_transform(
                trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0), (cx, -d / 2 - 0.05, cz))))
    return parts


def _monitor(rng, version):
    w, h, t = rng.uniform(0.5, 0.8), rng.uniform(0.3, 0.5), rng.uniform(0.03, 0.07)
    neck = rng.uniform(0.1, 0.25)
    base_w, base_d = rng.uniform(0.2, 0.35), rng.uniform(0.15, 0.25)
    parts = [_box((base_w, base_d, 0.03), (0, 0, 0.015)), _box((0.05, 0.04, neck), (0, 0.02, 0.03 + neck / 2)),
             _box((w, t, h), (0, 0, 0.03 + neck + h / 2))]
    housing = rng.random() < 0.5  # back housing
    if housing or version >= 2:
        parts.append(_box((w * 0.6, t * 2, h * 0.6), (0, t, 0.03 + neck + h / 2)))
    if version >= 2:  # the base's foot reaches forward, under the screen
        parts.append(_box((base_w * 0.5, base_d * 0.8, 0.03), (0, -base_d * 0.6, 0.015)))
    return parts


def _night_stand(rng, version):
    w, d, h = rng.uniform(0.4, 0.6), rng.uniform(0.35, 0.5), rng.uniform(0.45, 0.65)
    leg = rng.uniform(0.0, 0.15)
    parts = [_box((w, d, h), (0, 0, leg + h / 2))]
    if leg > 0.03:
        parts += _legs(rng, w, d, leg, 0.05, rng.random() < 0.5)
    n = int(rng.integers(1, 3))
    for k in range(n):
        parts.append(_box((w * 0.85, 0.03, h / n * 0.7), (0, -d / 2 - 0.015, leg + (k + 0.5) * h / n)))
    return parts


def _sofa(rng, version):
    w, d = rng.uniform(1.4, 2.2), rng.uniform(0.8, 1.0)
    seat_h, back_h, arm_h = rng.uniform(0.35, 0.45), rng.uniform(0.35, 0.5), rng.uniform(0.15, 0.3)
    arm_w = rng.uniform(0.12, 0.25)
    parts = [_box((w, d, seat_h), (0, 0, seat_h / 2)), _box((w, 0.2, back_h), (0, d / 2 - 0.1, seat_h + back_h / 2))]
    for s in (-1, 1):
        parts.append(_box((arm_w, d, arm_h), (s * (w / 2 - arm_w / 2), 0, seat_h + arm_h / 2)))
    if rng.random() < 0.5:  # an L-shaped chaise on one side
        parts.append(_box((w * 0.35, d * 0.7, seat_h), (rng.choice([-1, 1]) * w * 0.3, -d * 0.8, seat_h / 2)))
    if version >= 2:  # seat cushions with gaps between them, and feet: a sofa has an up and a front
        n, cushion = int(rng.integers(2, 4)), rng.uniform(0.08, 0.14)
        inner = w - 2 * arm_w
        for k in range(n):
            cx = -inner / 2 + (k + 0.5) * inner / n
            parts.append(_box((inner / n - 0.03, d - 0.25, cushion), (cx, -0.1, seat_h + cushion / 2)))
        foot = rng.uniform(0.06, 0.12)
        parts = [p.apply_translation((0, 0, foot)) for p in parts]
        parts += _legs(rng, w, d, foot, 0.06, rng.random() < 0.5, inset=0.04)
    return parts


def _table(rng, version):
    h = rng.uniform(0.45, 0.8)
    t = rng.uniform(0.03, 0.07)
    if rng.random() < 0.4:  # round top, pedestal or legs
        r = rng.uniform(0.4, 0.7)
        parts = [_cyl(r, t, (0, 0, h - t / 2), sections=40)]
        if rng.random() < 0.5:
            parts += [_cyl(0.05, h - t, (0, 0, (h - t) / 2)), _cyl(r * 0.5, 0.04, (0, 0, 0.02), sections=32)]
        else:
            n = int(rng.integers(3, 5))
            for k in range(n):
                a = 2 * np.pi * k / n
                parts.append(_cyl(0.03, h - t, (0.7 * r * np.cos(a), 0.7 * r * np.sin(a), (h - t) / 2), sections=12))
    else:
        w, d = rng.uniform(0.8, 1.8), rng.uniform(0.6, 1.0)
        parts = [_box((w, d, t), (0, 0, h - t / 2))] + _legs(rng, w, d, h - t, rng.uniform(0.04, 0.08), rng.random() < 0.4,
                                                            inset=rng.uniform(0, 0.1))
    return parts


def _toilet(rng, version):
    bowl_r, bowl_h = rng.uniform(0.18, 0.24), rng.uniform(0.35, 0.42)
    stretch = rng.uniform(1.2, 1.5)
    bowl = _cyl(bowl_r, bowl_h, (0, 0, bowl_h / 2), sections=32)
    bowl.apply_scale((1.0, stretch, 1.0))
    inner = _cyl(bowl_r * 0.75, bowl_h, (0, 0, bowl_h / 2 + 0.12), sections=32)
    inner.apply_scale((1.0, stretch, 1.0))
    bowl = trimesh.boolean.difference([bowl, inner], engine="manifold")
    tank_w, tank_h = rng.uniform(0.35, 0.45), rng.uniform(0.3, 0.45)
    back = bowl_r * stretch
    parts = [bowl, _box((tank_w, 0.18, tank_h), (0, back + 0.05, bowl_h + tank_h / 2 - 0.05)),
             _box((0.25, 0.2, bowl_h), (0, back * 0.6, bowl_h / 2))]
    if rng.random() < 0.6:  # lid up
        parts.append(_box((bowl_r * 1.8, 0.03, bowl_r * stretch * 1.6), (0, back - 0.02, bowl_h + bowl_r * stretch * 0.8)))
    return parts


_BUILDERS = {
    "bathtub": _bathtub, "bed": _bed, "chair": _chair, "desk": _desk, "dresser": _dresser, "monitor": _monitor,
    "night_stand": _night_stand, "sofa": _sofa, "table": _table, "toilet": _toilet,
}
SYNTH_CLASSES = tuple(_BUILDERS)


def make_model(cls: str, seed: int, version: int = 1) -> trimesh.Trimesh:
    """A watertight CAD-like mesh of a ModelNet10 class; ``seed`` picks the instance, ``version``
    the version of the models (:data:`MODEL_VERSIONS`; the module's docstring says what 2 adds)."""
    if cls not in _BUILDERS:
        raise ValueError(f"`cls` must be one of {SYNTH_CLASSES}, got {cls!r}.")
    if version not in MODEL_VERSIONS:
        raise ValueError(f"`version` (of the modelnet10-synth models) must be one of {MODEL_VERSIONS}, got {version!r}.")
    rng = np.random.default_rng([SYNTH_CLASSES.index(cls), int(seed)])
    mesh = trimesh.boolean.union(_BUILDERS[cls](rng, version), engine="manifold")
    mesh.apply_translation(-(mesh.bounds[0] + mesh.bounds[1]) / 2)
    return mesh
