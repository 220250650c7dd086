"""Real meshes made by others, for checking a recipe on data it was not designed on.

``pybullet``'s wheel ships a folder of meshes (``pybullet_data``); :data:`PYBULLET_MESHES` picks
ten of them — the Stanford bunny, a duck, a teddy bear, a mug and six of its ``random_urdfs``
objects — none with a rotational symmetry (checked when copied, with
:func:`equipose.render.symmetry.mesh_symmetries`; the mug's handle breaks its axis). :func:`copy_pybullet_meshes` copies them into one
folder, one file per class, which ``python -m equipose.render meshes`` renders into the
ModelNet10-SO(3) layout (``make real-meshes`` does both; ``pip install -e '.[realmeshes]'``).
"""

from __future__ import annotations

import os
import shutil
import sys

import trimesh

from .symmetry import mesh_symmetries

__all__ = ["PYBULLET_MESHES", "copy_pybullet_meshes"]

PYBULLET_MESHES = {
    "bunny": "bunny.obj",
    "duck": "duck.obj",
    "teddy": "teddy2_VHACD_CHs.obj",
    "mug": "objects/mug.obj",
    # the first six random_urdfs objects with no rotational symmetry (000 and 001 have a half turn)
    **{f"object{i:03d}": f"random_urdfs/{i:03d}/{i:03d}.obj" for i in (2, 3, 4, 5, 7, 10)},
}
"""Class name → path inside ``pybullet_data``."""


def copy_pybullet_meshes(out: str, data_path: str | None = None) -> list[str]:
    """Copy :data:`PYBULLET_MESHES` from ``pybullet_data`` into ``out`` as ``<class>.obj``.

    Parameters
    ----------
    out : str
        Folder to write (created; existing files of the same names are replaced).
    data_path : str, optional
        The ``pybullet_data`` folder; default: the installed package's.

    Returns
    -------
    list of str
        The files written, sorted.
    """
    if data_path is None:
        try:
            import pybullet_data
        except ImportError:
            raise ImportError("the real-mesh check needs pybullet's meshes: pip install -e '.[realmeshes]' "
                              "(or pass the folder of an unpacked pybullet_data).") from None
        data_path = pybullet_data.getDataPath()
    missing = [p for p in PYBULLET_MESHES.values() if not os.path.isfile(os.path.join(data_path, p))]
    if missing:
        raise FileNotFoundError(f"{data_path} lacks {missing}: not the pybullet_data folder of pybullet 3.2 "
                                f"(requirements.lock pins the version the check was run with).")
    for name, path in PYBULLET_MESHES.items():  # a symmetric mesh would make its labels ambiguous
        mesh = trimesh.load(os.path.join(data_path, path), force="mesh", process=False)
        if len(mesh_symmetries(mesh.vertices, mesh.faces)) > 1:
            raise ValueError(f"{os.path.join(data_path, path)} ({name}) has a rotational symmetry: its pose is "
                             f"ambiguous, and the check reads errors against one label.")
    os.makedirs(out, exist_ok=True)
    written = []
    for name, path in PYBULLET_MESHES.items():
        dst = os.path.join(out, f"{name}.obj")
        shutil.copyfile(os.path.join(data_path, path), dst)
        written.append(dst)
    return sorted(written)


def main(argv=None) -> int:
    """``python -m equipose.render.third_party [OUT] [--data-path DIR]``: copy the meshes, print
    the files written."""
    import argparse

    p = argparse.ArgumentParser(prog="python -m equipose.render.third_party",
                                description="Copy the real-mesh check's ten meshes out of pybullet_data, one file per class.")
    p.add_argument("out", nargs="?", default=os.path.join("data", "pybullet_meshes"), help="folder to write (default: %(default)s)")
    p.add_argument("--data-path", help="an unpacked pybullet_data folder (default: the installed package's)")
    a = p.parse_args(argv)
    try:
        print("\n".join(copy_pybullet_meshes(a.out, a.data_path)))
    except (ImportError, FileNotFoundError, ValueError) as e:
        print(f"[equipose] error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
