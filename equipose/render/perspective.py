"""Headless pinhole rendering of coloured meshes already placed in the camera frame.

The camera frame is equipose's (:mod:`equipose.render.camera`): the camera sits at the origin
looking along −y, image columns follow +x and rows +z. A point ``p`` lands at the 0-based
continuous pixel ``(u, v) = (px + f·x/(−y), py + f·z/(−y))`` (f in pixels; pixel i spans
[i, i + 1]) — :func:`equipose.render.pascal_camera.camera_to_pixels`. Shading is the same as the
orthographic :class:`~equipose.render.renderer.Renderer` (flat Lambertian, ``LIGHT`` in the camera
frame, ``AMBIENT``), and each image comes with its coverage mask, so that a caller composites the
object over a background of its own.

Backends as :class:`~equipose.render.renderer.Renderer`: ``"egl"`` (moderngl, headless) and
``"trimesh"`` (ray casting from the camera centre), ``"auto"`` tries EGL first.
"""

from __future__ import annotations

import numpy as np

from .camera import AMBIENT, LIGHT
from .renderer import _face_arrays, choose_backend, create_egl_context

__all__ = ["PerspectiveRenderer"]

_VERTEX_SHADER = """
#version 330
uniform vec4 camera;   // focal (pixels), px, py (0-based pixels), unused
uniform vec2 size;     // width, height (pixels)
uniform vec2 depth;    // near, far
uniform vec3 light;
in vec3 in_position;   // camera frame: columns +x, rows +z, looking along -y
in vec3 in_normal;
in vec3 in_color;
out vec3 v_color;
void main() {
    float shade = %(ambient)f + (1.0 - %(ambient)f) * max(dot(in_normal, light), 0.0);
    v_color = in_color * shade;
    float w = -in_position.y;
    float near = depth.x, far = depth.y;
    // NDC x = 2u/W - 1, NDC y = 1 - 2v/H (rows read back top first)
    gl_Position = vec4(2.0 * camera.x * in_position.x / size.x + (2.0 * camera.y / size.x - 1.0) * w,
                       -2.0 * camera.x * in_position.z / size.y + (1.0 - 2.0 * camera.z / size.y) * w,
                       (far + near) / (far - near) * w - 2.0 * far * near / (far - near),
                       w);
}
"""
_FRAGMENT_SHADER = """
#version 330
in vec3 v_color;
out vec4 f_color;
void main() { f_color = vec4(v_color, 1.0); }
"""


class PerspectiveRenderer:
    """Render coloured meshes through a pinhole camera to RGB images and coverage masks.

    Parameters
    ----------
    backend : {"auto", "egl", "trimesh"}
    """

    def __init__(self, backend: str = "auto"):
        self._ctx, self._fbos = None, {}
        self.backend, self.fallback_reason = choose_backend(backend, self._init_egl)

    def _init_egl(self):
        ctx = self._ctx = create_egl_context()
        self._prog = ctx.program(vertex_shader=_VERTEX_SHADER % {"ambient": AMBIENT}, fragment_shader=_FRAGMENT_SHADER)
        self._prog["light"].write(LIGHT.astype("f4").tobytes())

    def render(self, vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray, width: int, height: int,
               focal: float, px: float, py: float) -> tuple[np.ndarray, np.ndarray]:
        """One image of a mesh whose ``vertices`` (V, 3) are in the camera frame, in front of it
        (y < 0).

        Parameters
        ----------
        vertices : (V, 3) float
        faces : (F, 3) int
        colors : (V, 3) float
            Per-vertex RGB in [0, 1].
        width, height : int
        focal : float
            Focal length in pixels.
        px, py : float
            Principal point, 0-based continuous pixels.

        Returns
        -------
        rgb : (height, width, 3) uint8
            Black where the mesh is not.
        mask : (height, width) bool
            Pixels the mesh covers.
        """
        v = np.asarray(vertices, dtype=np.float64)
        if (v[:, 1] >= 0).any():
            raise ValueError("every vertex must be in front of the camera (camera-frame y < 0).")
        f = np.asarray(faces, dtype=np.int64)
        if self.backend == "egl":
            return self._render_egl(v, f, colors, width, height, focal, px, py)
        return self._render_rays(v, f, colors, width, height, focal, px, py)

    def _render_egl(self, v, f, colors, width, height, focal, px, py):
        ctx = self._ctx
        fbo = self._fbos.get((width, height))
        if fbo is None:
            fbo = self._fbos[(width, height)] = ctx.simple_framebuffer((width, height), components=4)
        pos, nrm, col = _face_arrays(v, f, colors)
        data = np.concatenate([pos, nrm, col], axis=1).astype("f4")
        vbo = ctx.buffer(data.tobytes())
        vao = ctx.vertex_array(self._prog, [(vbo, "3f 3f 3f", "in_position", "in_normal", "in_color")])
        depth = -v[:, 1]
        near, far = max(depth.min() * 0.5, 1e-3), depth.max() * 2.0
        try:
            self._prog["camera"].value = (float(focal), float(px), float(py), 0.0)
            self._prog["size"].value = (float(width), float(height))
            self._prog["depth"].value = (float(near), float(far))
            fbo.use()
            ctx.enable(ctx.DEPTH_TEST)
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            vao.render()
            img = np.frombuffer(fbo.read(components=4), dtype=np.uint8).reshape(height, width, 4)[::-1]
        finally:
            vao.release()
            vbo.release()
        return np.ascontiguousarray(img[..., :3]), img[..., 3] > 127

    def _render_rays(self, v, f, colors, width, height, focal, px, py):
        import trimesh

        mesh = trimesh.Trimesh(vertices=v, faces=f, process=False)
        vv, uu = np.meshgrid(np.arange(height) + 0.5, np.arange(width) + 0.5, indexing="ij")
        directions = np.stack([(uu.ravel() - px) / focal, -np.ones(uu.size), (vv.ravel() - py) / focal], axis=1)
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        origins = np.zeros_like(directions)
        tri, ray, _ = mesh.ray.intersects_id(origins, directions, multiple_hits=False, return_locations=True)
        img = np.zeros((width * height, 3), dtype=np.float64)
        normal = mesh.face_normals[tri]
        shade = AMBIENT + (1 - AMBIENT) * np.clip(normal @ LIGHT, 0, None)
        img[ray] = np.asarray(colors, dtype=np.float64)[f[tri]].mean(1) * shade[:, None]
        mask = np.zeros(width * height, dtype=bool)
        mask[ray] = True
        rgb = np.clip(np.round(img * 255), 0, 255).astype(np.uint8).reshape(height, width, 3)
        return rgb, mask.reshape(height, width)
