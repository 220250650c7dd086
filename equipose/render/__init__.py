"""``equipose.render`` — offline rendering of datasets in the real on-disk layouts.

``python -m equipose.render {modelnet10-synth,meshes,symsol} --out DIR [options]``. The camera
convention is in :mod:`equipose.render.camera`.
"""

from .camera import normalize_vertices, project
from .jobs import render_meshes, render_modelnet10_synth, render_symsol
from .renderer import BACKENDS, Renderer
from .shapes import MODEL_VERSIONS, SYNTH_CLASSES, make_model
from .solids import SOLIDS, make_solid

__all__ = ["Renderer", "BACKENDS", "render_modelnet10_synth", "render_meshes", "render_symsol",
           "make_model", "SYNTH_CLASSES", "MODEL_VERSIONS", "make_solid", "SOLIDS", "normalize_vertices", "project"]
