"""Headless rendering of meshes under rotations (see :mod:`equipose.render.camera`).

Two backends produce the same images up to rasterisation detail:

- ``"egl"`` — moderngl with the headless EGL backend (Mesa llvmpipe on machines without a
  GPU), ~1 000 images/s at 224² here;
- ``"trimesh"`` — ray casting with trimesh and Embree (pure pip), used automatically when no
  EGL context can be created; ~10× slower.

``backend="auto"`` tries EGL and falls back, reporting the choice in ``Renderer.backend``.
One renderer (one GL context) serves any number of meshes and images.
"""

from __future__ import annotations

import numpy as np

from .camera import AMBIENT, LIGHT, normalize_vertices

__all__ = ["Renderer", "BACKENDS", "choose_backend", "create_egl_context"]

BACKENDS = ("auto", "egl", "trimesh")

_VERTEX_SHADER = """
#version 330
uniform mat3 rotation;
uniform vec3 light;
in vec3 in_position;
in vec3 in_normal;
in vec3 in_color;
out vec3 v_color;
void main() {
    vec3 p = rotation * in_position;
    vec3 n = rotation * in_normal;
    float shade = %(ambient)f + (1.0 - %(ambient)f) * max(dot(n, light), 0.0);
    v_color = in_color * shade;
    // column = +x, row = +z (top to bottom, so NDC y = -z), nearer = larger y (NDC depth = -y)
    gl_Position = vec4(p.x, -p.z, -0.5 * p.y, 1.0);
}
"""
_FRAGMENT_SHADER = """
#version 330
in vec3 v_color;
out vec4 f_color;
void main() { f_color = vec4(v_color, 1.0); }
"""


def choose_backend(backend: str, init_egl) -> tuple[str, str | None]:
    """``(backend, fallback_reason)`` of a renderer asked for ``backend``: ``"egl"`` when
    ``init_egl()`` succeeds, else ``"trimesh"`` with the reason (``"auto"``), or a RuntimeError
    naming the packages to install (``"egl"``)."""
    if backend not in BACKENDS:
        raise ValueError(f"`backend` must be one of {BACKENDS}, got {backend!r}.")
    if backend == "trimesh":
        return "trimesh", None
    try:
        init_egl()
    except Exception as err:  # noqa: BLE001 - any EGL failure means: fall back
        if backend == "egl":
            raise RuntimeError(f"EGL rendering is unavailable ({err}); use backend='trimesh' or install "
                               f"libegl1, libegl-mesa0 and libgl1-mesa-dri.") from err
        return "trimesh", str(err)
    return "egl", None


def create_egl_context():
    """A headless moderngl context on EGL (Mesa llvmpipe without a GPU).

    triton (torch's compiler backend, imported by ``torch._dynamo``) carries its own LLVM, and
    loading it into a process where Mesa has already loaded LLVM crashes that process; so triton,
    where it is installed, is loaded first, and the order of later imports no longer matters.
    """
    import importlib
    import importlib.util

    if importlib.util.find_spec("triton") is not None:
        importlib.import_module("triton")
    import moderngl

    try:
        return moderngl.create_standalone_context(backend="egl")
    except Exception:  # noqa: BLE001 - without the -dev packages the plain names are missing
        return moderngl.create_standalone_context(backend="egl", libgl="libGL.so.1", libegl="libEGL.so.1")


def _face_arrays(vertices, faces, colors):
    """Un-indexed triangles with flat normals: positions, normals, colours, each (3F, 3)."""
    tri = vertices[faces]  # (F, 3, 3)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    col = np.ones_like(tri) if colors is None else np.asarray(colors, dtype=np.float64)[faces]
    return tri.reshape(-1, 3), np.repeat(normal, 3, axis=0), col.reshape(-1, 3)


class Renderer:
    """Render meshes to uint8 images.

    Parameters
    ----------
    size : int
        Square image size in pixels.
    backend : {"auto", "egl", "trimesh"}
    background : float
        Background intensity in [0, 1].
    """

    def __init__(self, size: int = 224, backend: str = "auto", background: float = 0.0):
        self.size, self.background = size, background
        self._ctx = None
        self.backend, self.fallback_reason = choose_backend(backend, self._init_egl)

    def _init_egl(self):
        ctx = create_egl_context()
        self._ctx = ctx
        self._prog = ctx.program(vertex_shader=_VERTEX_SHADER % {"ambient": AMBIENT}, fragment_shader=_FRAGMENT_SHADER)
        self._prog["light"].write(LIGHT.astype("f4").tobytes())
        self._fbo = ctx.simple_framebuffer((self.size, self.size), components=3)

    def render(self, vertices: np.ndarray, faces: np.ndarray, rotation: np.ndarray, colors: np.ndarray | None = None,
               normalize: bool = True) -> np.ndarray:
        """Image (size, size, 3) uint8 of the mesh rotated by ``rotation`` (3, 3).

        ``colors`` are per-vertex RGB in [0, 1] (white by default); ``normalize`` centres and
        scales the mesh into the unit ball first.
        """
        return self.render_views(vertices, faces, np.asarray(rotation)[None], colors, normalize)[0]

    def render_views(self, vertices: np.ndarray, faces: np.ndarray, rotations: np.ndarray,
                     colors: np.ndarray | None = None, normalize: bool = True) -> np.ndarray:
        """Images (N, size, size, 3) uint8 of one mesh under N rotations (N, 3, 3); the mesh is
        uploaded once."""
        v = normalize_vertices(vertices) if normalize else np.asarray(vertices, dtype=np.float64)
        f = np.asarray(faces, dtype=np.int64)
        rots = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
        if self.backend == "egl":
            return self._render_egl(v, f, rots, colors)
        return np.stack([self._render_rays(v, f, r, colors) for r in rots])

    def _render_egl(self, v, f, rots, colors):
        pos, nrm, col = _face_arrays(v, f, colors)
        data = np.concatenate([pos, nrm, col], axis=1).astype("f4")
        vbo = self._ctx.buffer(data.tobytes())
        vao = self._ctx.vertex_array(self._prog, [(vbo, "3f 3f 3f", "in_position", "in_normal", "in_color")])
        out = np.empty((len(rots), self.size, self.size, 3), dtype=np.uint8)
        try:
            self._fbo.use()
            self._ctx.enable(self._ctx.DEPTH_TEST)
            for i, rot in enumerate(rots):
                self._prog["rotation"].write(rot.astype("f4").T.tobytes())  # GLSL matrices are column-major
                self._fbo.clear(self.background, self.background, self.background, depth=1.0)
                vao.render()
                img = np.frombuffer(self._fbo.read(components=3), dtype=np.uint8).reshape(self.size, self.size, 3)
                out[i] = img[::-1]  # GL rows start at the bottom
        finally:
            vao.release()
            vbo.release()
        return out

    def _render_rays(self, v, f, rot, colors):
        import trimesh

        mesh = trimesh.Trimesh(vertices=v @ rot.T, faces=f, process=False)
        n = self.size
        centres = (np.arange(n) + 0.5) / n * 2 - 1
        zz, xx = np.meshgrid(centres, centres, indexing="ij")  # row ↔ z, column ↔ x
        origins = np.stack([xx.ravel(), np.full(n * n, 2.0), zz.ravel()], axis=1)
        directions = np.tile([0.0, -1.0, 0.0], (n * n, 1))
        tri, ray, _ = mesh.ray.intersects_id(origins, directions, multiple_hits=False, return_locations=True)
        img = np.full((n * n, 3), self.background, dtype=np.float64)
        normal = mesh.face_normals[tri]
        shade = AMBIENT + (1 - AMBIENT) * np.clip(normal @ LIGHT, 0, None)
        col = np.ones((len(tri), 3)) if colors is None else np.asarray(colors, dtype=np.float64)[f[tri]].mean(1)
        img[ray] = col * shade[:, None]
        return np.clip(np.round(img * 255), 0, 255).astype(np.uint8).reshape(n, n, 3)
