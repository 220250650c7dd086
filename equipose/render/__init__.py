"""``equipose.render`` — offline rendering of datasets in the real on-disk layouts.

``python -m equipose.render {modelnet10-synth,meshes,symsol,pascal3d-synth} --out DIR [options]``.
The camera convention is in :mod:`equipose.render.camera`; the PASCAL3D+ stand-in's perspective
camera (the release's ``project_3d``) in :mod:`equipose.render.pascal_camera`.
"""

from .camera import normalize_vertices, project
from .jobs import render_meshes, render_modelnet10_synth, render_symsol
from .pascal_job import render_pascal3d_synth
from .renderer import BACKENDS, Renderer
from .shapes import MODEL_VERSIONS, SYNTH_CLASSES, make_model
from .solids import SOLIDS, make_solid

__all__ = ["Renderer", "BACKENDS", "render_modelnet10_synth", "render_meshes", "render_symsol", "render_pascal3d_synth",
           "make_model", "SYNTH_CLASSES", "MODEL_VERSIONS", "make_solid", "SOLIDS", "normalize_vertices", "project"]
