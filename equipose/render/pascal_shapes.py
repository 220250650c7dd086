"""Procedural coloured models of the twelve PASCAL3D+ classes (``pascal3d-synth``).

Each class is an assembly of trimesh primitives (boxes, cylinders, cones, spheres), coloured per
part, with proportions and colours drawn per instance from a ``numpy.random.Generator``: every
(class, seed) gives a distinct model. Models are in PASCAL3D+'s CAD frame: **+z up, front
towards −y** (azimuth 0 looks at the front), centred at their bounding-box centre and scaled
into the unit ball. The parts that tell front from back are there and coloured apart —
headlights and taillights, windscreens, a screen and its rear housing, a bow and a stern, a
chair's back — so that the classes have the rotational symmetries of the real objects
(:data:`PASCAL_SYMMETRIES`): a bottle turns into itself about its axis, a rectangular dining
table under a half turn about z, every other class under none.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

__all__ = ["PascalModel", "make_pascal_model", "PASCAL_SYMMETRIES", "PASCAL_SYNTH_CLASSES"]

PASCAL_SYNTH_CLASSES = ("aeroplane", "bicycle", "boat", "bottle", "bus", "car", "chair", "diningtable", "motorbike", "sofa",
                        "train", "tvmonitor")
# the rotations (about +z, the up axis) that map each class's models onto themselves
PASCAL_SYMMETRIES = {**{c: "none" for c in PASCAL_SYNTH_CLASSES}, "bottle": "continuous about z",
                     "diningtable": "half turn about z"}

_DARK, _GLASS, _LIGHT, _RED = (0.12, 0.12, 0.13), (0.35, 0.55, 0.8), (1.0, 0.95, 0.6), (0.85, 0.05, 0.05)


@dataclass
class PascalModel:
    """A coloured triangle mesh in the CAD frame (+z up, front towards −y, in the unit ball).

    Attributes
    ----------
    vertices : (V, 3) float64
    faces : (F, 3) int64
    colors : (V, 3) float64
        Per-vertex RGB in [0, 1] (each part has its own vertices, so colours are per part).
    """

    vertices: np.ndarray
    faces: np.ndarray
    colors: np.ndarray


class _Parts:
    def __init__(self):
        self.meshes, self.colors = [], []

    def add(self, mesh, color):
        self.meshes.append(mesh)
        self.colors.append(np.tile(np.asarray(color, dtype=np.float64), (len(mesh.vertices), 1)))
        return self

    def box(self, size, centre, color):
        return self.add(trimesh.creation.box(extents=size).apply_translation(centre), color)

    def cyl(self, radius, height, centre, color, axis="z", sections=20):
        mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
        return self.add(_orient(mesh, axis).apply_translation(centre), color)

    def cone(self, radius, height, centre, color, axis="z", sections=20):
        mesh = trimesh.creation.cone(radius=radius, height=height, sections=sections)  # base at 0, tip at +height
        return self.add(_orient(mesh, axis).apply_translation(centre), color)

    def sphere(self, radius, centre, color):
        return self.add(trimesh.creation.icosphere(subdivisions=1, radius=radius).apply_translation(centre), color)

    def model(self) -> PascalModel:
        mesh = trimesh.util.concatenate(self.meshes)
        v = np.asarray(mesh.vertices, dtype=np.float64)
        v = v - (v.min(0) + v.max(0)) / 2
        v = v / np.linalg.norm(v, axis=1).max()
        return PascalModel(v, np.asarray(mesh.faces, dtype=np.int64), np.concatenate(self.colors))


def _orient(mesh, axis):
    """A z-aligned primitive turned to point along +x, −x, +y, −y or ±z."""
    turns = {"z": np.eye(4), "x": trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]),
             "-x": trimesh.transformations.rotation_matrix(-np.pi / 2, [0, 1, 0]),
             "y": trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]),
             "-y": trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])}
    return mesh.apply_transform(turns[axis])


def _paint(rng):
    """A saturated body colour."""
    hue = rng.uniform(0, 1)
    rgb = np.array([abs(((hue * 6 + k) % 6) - 3) - 1 for k in (0, 4, 2)]).clip(0, 1)
    return 0.25 + 0.6 * rgb


def _wheels(p, rng, xs, ys, radius, width, color=_DARK):
    for x in xs:
        for y in ys:
            p.cyl(radius, width, (x, y, radius), color, axis="x")


def _aeroplane(rng):
    p, body = _Parts(), _paint(rng) * 0.3 + 0.65
    length, r = rng.uniform(1.6, 2.2), rng.uniform(0.09, 0.14)
    p.cyl(r, length, (0, 0, 0), body, axis="y")
    p.cone(r, rng.uniform(0.2, 0.35), (0, -length / 2, 0), body, axis="-y")            # nose at the front (−y)
    p.box((0.1, 0.06, 0.05), (0, -length / 2 + 0.12, r * 0.8), _GLASS)                 # cockpit windows
    span, chord = rng.uniform(1.6, 2.2), rng.uniform(0.25, 0.4)
    p.box((span, chord, 0.03), (0, -0.05 * length, -r * 0.3), body)
    for s in (-1, 1):                                                                 # engines under the wings
        p.cyl(0.05, 0.25, (s * span * 0.25, -0.05 * length - chord * 0.4, -r * 0.3 - 0.07), _DARK, axis="y")
    p.box((0.6 * chord * 2, 0.2, 0.025), (0, length / 2 - 0.12, 0.02), body)            # tailplane
    p.box((0.03, 0.25, rng.uniform(0.3, 0.45)), (0, length / 2 - 0.12, r + 0.15), _paint(rng))  # fin at the back
    return p


def _bicycle(rng):
    p, frame = _Parts(), _paint(rng)
    r, base = rng.uniform(0.3, 0.36), rng.uniform(0.95, 1.15)
    for y in (-base / 2, base / 2):
        p.add(trimesh.creation.torus(major_radius=r, minor_radius=0.025, major_sections=24, minor_sections=6)
              .apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])).apply_translation((0, y, r)), _DARK)
    hub = r
    p.box((0.04, base * 0.6, 0.04), (0, 0, hub + 0.25), frame)                           # top tube
    p.box((0.04, base * 0.55, 0.04), (0, 0.05, hub), frame)                             # down tube
    p.box((0.04, 0.04, 0.5), (0, -base / 2 + 0.05, hub + 0.25), frame)                  # fork at the front
    p.box((0.5, 0.04, 0.04), (0, -base / 2 + 0.08, hub + 0.52), _DARK)                  # handlebar across
    p.box((0.12, 0.22, 0.05), (0, base * 0.18, hub + 0.4), _DARK)                       # saddle towards the back
    p.box((0.04, 0.04, 0.15), (0, base * 0.18, hub + 0.32), frame)
    return p


def _boat(rng):
    p, hull = _Parts(), _paint(rng)
    length, width, height = rng.uniform(1.6, 2.2), rng.uniform(0.45, 0.65), rng.uniform(0.2, 0.3)
    # hull: a box with a pointed bow at the front (−y)
    pts = [(x, y, z) for z in (0.0, height) for (x, y) in
           ((-width / 2, length / 2), (width / 2, length / 2), (width / 2, -length / 4), (-width / 2, -length / 4),
            (0, -length / 2))]
    bottom = [(x * 0.7, y * 0.9, -0.08) for (x, y, _) in pts[:5]]
    p.add(trimesh.convex.convex_hull(np.array(pts + bottom)), hull)
    p.box((width * 0.7, length * 0.3, rng.uniform(0.2, 0.35)), (0, length * 0.15, height + 0.12), (0.92, 0.92, 0.9))
    p.box((width * 0.72, 0.02, 0.08), (0, length * 0.15 - length * 0.15 - 0.005, height + 0.18), _GLASS)
    if rng.random() < 0.6:
        p.cyl(0.02, rng.uniform(0.5, 0.9), (0, -length * 0.05, height + 0.4), _DARK)      # mast
    return p


def _bottle(rng):
    p, glass = _Parts(), (0.2 + 0.5 * rng.random(), 0.5 + 0.3 * rng.random(), 0.25 + 0.3 * rng.random())
    r, h = rng.uniform(0.12, 0.2), rng.uniform(0.5, 0.8)
    p.cyl(r, h, (0, 0, h / 2), glass, sections=32)
    p.cone(r, 0.2, (0, 0, h), glass, sections=32)
    p.cyl(r * 0.35, 0.25, (0, 0, h + 0.2), glass, sections=32)
    p.cyl(r * 0.4, 0.05, (0, 0, h + 0.35), _RED if rng.random() < 0.5 else _DARK, sections=32)
    p.cyl(r * 1.01, h * 0.35, (0, 0, h * 0.5), (0.95, 0.95, 0.9), sections=32)           # label all round
    return p


def _bus(rng):
    p, body = _Parts(), _paint(rng)
    w, length, h = rng.uniform(0.5, 0.6), rng.uniform(2.0, 2.6), rng.uniform(0.65, 0.8)
    p.box((w, length, h), (0, 0, 0.12 + h / 2), body)
    for s in (-1, 1):                                                                    # side windows
        p.box((0.01, length * 0.85, h * 0.3), (s * w / 2, length * 0.04, 0.12 + h * 0.7), _GLASS)
    p.box((w * 0.9, 0.01, h * 0.45), (0, -length / 2, 0.12 + h * 0.62), _GLASS)          # windscreen at the front
    for s in (-1, 1):
        p.box((0.08, 0.01, 0.05), (s * w * 0.35, -length / 2, 0.22), _LIGHT)
        p.box((0.06, 0.01, 0.08), (s * w * 0.38, length / 2, 0.25), _RED)
    _wheels(p, rng, (-w / 2 + 0.04, w / 2 - 0.04), (-length * 0.32, length * 0.32), 0.12, 0.08)
    return p


def _car(rng):
    p, body = _Parts(), _paint(rng)
    w, length = rng.uniform(0.7, 0.85), rng.uniform(1.6, 2.0)
    h = rng.uniform(0.25, 0.32)
    p.box((w, length, h), (0, 0, 0.12 + h / 2), body)
    cabin = rng.uniform(0.4, 0.55) * length
    offset = rng.uniform(0.05, 0.15) * length                                            # cabin towards the back
    p.box((w * 0.85, cabin, 0.22), (0, offset, 0.12 + h + 0.11), body)
    p.box((w * 0.8, 0.01, 0.17), (0, offset - cabin / 2, 0.12 + h + 0.1), _GLASS)        # windscreen
    p.box((w * 0.8, 0.01, 0.15), (0, offset + cabin / 2, 0.12 + h + 0.1), _GLASS)
    for s in (-1, 1):
        p.box((0.15, 0.01, 0.06), (s * w * 0.32, -length / 2, 0.12 + h * 0.7), _LIGHT)   # headlights
        p.box((0.14, 0.01, 0.06), (s * w * 0.32, length / 2, 0.12 + h * 0.7), _RED)      # taillights
        p.box((0.01, cabin * 0.8, 0.13), (s * w * 0.425, offset, 0.12 + h + 0.11), _GLASS)
    _wheels(p, rng, (-w / 2 + 0.04, w / 2 - 0.04), (-length * 0.32, length * 0.3), 0.14, 0.1)
    return p


def _chair(rng):
    p, wood = _Parts(), _paint(rng) * 0.6 + 0.2
    w, d, seat, t = rng.uniform(0.45, 0.6), rng.uniform(0.45, 0.6), rng.uniform(0.42, 0.5), 0.05
    p.box((w, d, t), (0, 0, seat), wood)
    for sx in (-1, 1):
        for sy in (-1, 1):
            p.box((0.04, 0.04, seat), (sx * (w / 2 - 0.02), sy * (d / 2 - 0.02), seat / 2), wood)
    back = rng.uniform(0.45, 0.65)
    p.box((w, 0.05, back), (0, d / 2 - 0.025, seat + back / 2), wood)                    # back at +y
    p.box((w * 0.8, 0.055, back * 0.5), (0, d / 2 - 0.025, seat + back * 0.55), _paint(rng))  # cushion on it
    return p


def _diningtable(rng):
    p, wood = _Parts(), (0.45 + 0.3 * rng.random(), 0.3 + 0.2 * rng.random(), 0.15 + 0.1 * rng.random())
    w, d, h = rng.uniform(1.4, 2.0), rng.uniform(0.8, 1.0), rng.uniform(0.7, 0.78)
    p.box((w, d, 0.05), (0, 0, h), wood)
    inset = rng.uniform(0.05, 0.12)
    for sx in (-1, 1):
        for sy in (-1, 1):
            p.box((0.06, 0.06, h), (sx * (w / 2 - inset), sy * (d / 2 - inset), h / 2), wood)
    return p


def _motorbike(rng):
    p, body = _Parts(), _paint(rng)
    r, base = rng.uniform(0.26, 0.3), rng.uniform(1.1, 1.3)
    for y in (-base / 2, base / 2):
        p.cyl(r, 0.1, (0, y, r), _DARK, axis="x")
    p.box((0.22, base * 0.45, 0.22), (0, 0.0, r + 0.15), (0.4, 0.4, 0.42))                # engine
    p.box((0.28, base * 0.35, 0.14), (0, -base * 0.1, r + 0.33), body)                   # tank towards the front
    p.box((0.24, base * 0.35, 0.06), (0, base * 0.2, r + 0.32), _DARK)                   # seat at the back
    p.box((0.05, 0.05, 0.5), (0, -base / 2 + 0.05, r + 0.2), (0.6, 0.6, 0.6))           # fork
    p.box((0.6, 0.04, 0.04), (0, -base / 2 + 0.1, r + 0.47), _DARK)                      # handlebar
    p.sphere(0.07, (0, -base / 2 - 0.01, r + 0.38), _LIGHT)                              # headlight
    p.box((0.1, 0.03, 0.05), (0, base / 2 - 0.02, r + 0.32), _RED)
    return p


def _sofa(rng):
    p, cloth = _Parts(), _paint(rng) * 0.8
    w, d, seat = rng.uniform(1.5, 2.1), rng.uniform(0.75, 0.9), rng.uniform(0.38, 0.45)
    p.box((w, d, seat - 0.08), (0, 0, 0.08 + (seat - 0.08) / 2), cloth)
    back = rng.uniform(0.35, 0.5)
    p.box((w, 0.18, back), (0, d / 2 - 0.09, seat + back / 2), cloth)                    # back at +y
    for s in (-1, 1):
        p.box((0.15, d, 0.2), (s * (w / 2 - 0.075), 0, seat + 0.1), cloth * 0.85)        # arms
        for sy in (-1, 1):
            p.box((0.06, 0.06, 0.08), (s * (w / 2 - 0.08), sy * (d / 2 - 0.08), 0.04), _DARK)
    n = int(rng.integers(2, 4))
    for k in range(n):                                                                   # seat cushions
        p.box(((w - 0.3) / n - 0.02, d - 0.25, 0.08), (-w / 2 + 0.15 + (k + 0.5) * (w - 0.3) / n, -0.08, seat + 0.04),
              cloth * 1.1)
    return p


def _train(rng):
    p, body = _Parts(), _paint(rng)
    w, length, h = rng.uniform(0.45, 0.55), rng.uniform(2.6, 3.2), rng.uniform(0.55, 0.7)
    p.box((w, length, h), (0, 0.1, 0.12 + h / 2), body)
    # a sloped nose at the front (−y)
    y0 = -length / 2 + 0.1
    pts = [(sx * w / 2, y0, z) for sx in (-1, 1) for z in (0.12, 0.12 + h)] + \
          [(sx * w / 2, y0 - 0.35, 0.12) for sx in (-1, 1)] + [(sx * w / 2, y0 - 0.1, 0.12 + h) for sx in (-1, 1)]
    p.add(trimesh.convex.convex_hull(np.array(pts)), body * 0.8)
    p.box((w * 0.8, 0.02, h * 0.3), (0, y0 - 0.12, 0.12 + h * 0.8), _GLASS)
    p.box((w * 0.7, 0.03, 0.06), (0, y0 - 0.32, 0.2), _LIGHT)
    for s in (-1, 1):
        p.box((0.01, length * 0.8, h * 0.22), (s * w / 2, 0.15, 0.12 + h * 0.68), _GLASS)
    p.box((w * 0.95, length * 0.95, 0.1), (0, 0.1, 0.06), _DARK)                         # bogies
    return p


def _tvmonitor(rng):
    p, case = _Parts(), (0.1, 0.1, 0.1) if rng.random() < 0.6 else (0.8, 0.8, 0.8)
    w, h = rng.uniform(0.8, 1.1), rng.uniform(0.5, 0.7)
    stand = rng.uniform(0.12, 0.2)
    p.box((w, 0.06, h), (0, 0, stand + h / 2), case)
    p.box((w * 0.92, 0.01, h * 0.88), (0, -0.03, stand + h / 2), (0.1, 0.2, 0.45))        # screen at the front
    p.box((w * 0.6, rng.uniform(0.12, 0.2), h * 0.6), (0, 0.1, stand + h / 2), case)      # rear housing
    p.box((0.08, 0.08, stand), (0, 0.04, stand / 2), case)
    p.box((w * 0.45, 0.3, 0.03), (0, -0.04, 0.015), case)                               # base reaching forward
    p.sphere(0.015, (w * 0.4, -0.035, stand + 0.03), (0.2, 0.9, 0.3))                     # power light
    return p


_BUILDERS = {"aeroplane": _aeroplane, "bicycle": _bicycle, "boat": _boat, "bottle": _bottle, "bus": _bus, "car": _car,
             "chair": _chair, "diningtable": _diningtable, "motorbike": _motorbike, "sofa": _sofa, "train": _train,
             "tvmonitor": _tvmonitor}


def make_pascal_model(cls: str, seed: int) -> PascalModel:
    """The procedural model ``seed`` of PASCAL3D+ class ``cls`` (:data:`PASCAL_SYNTH_CLASSES`)."""
    if cls not in _BUILDERS:
        raise ValueError(f"unknown PASCAL3D+ class {cls!r}; known: {PASCAL_SYNTH_CLASSES}.")
    return _BUILDERS[cls](np.random.default_rng([PASCAL_SYNTH_CLASSES.index(cls), seed])).model()
