"""``python -m equipose.predict IMAGE [IMAGE ...] --ckpt PATH [--level 5] [--plots DIR]``

Prints each image's predicted rotation (matrix, scalar-first quaternion, e3nn Y-X-Y and Z-Y-Z
Euler angles in degrees) and saves its SO(3) distribution plot.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import torch
from PIL import Image

from equipose import so3
from equipose.data.images import to_tensor
from equipose.platform.plots import close, plot_so3_distribution
from equipose.platform.run import load_module


def predict_images(paths, ckpt: str, level: int = 5, normalize: str = "none"):
    """[(path, rotation (3, 3), Ψ (M,) for the Wigner head else None)] for image files."""
    module = load_module(ckpt).eval()
    size = module.model.image_size
    out = []
    for path in paths:
        if not os.path.isfile(path):
            raise FileNotFoundError(f"image {path} does not exist.")
        with Image.open(path) as im:
            arr = np.array(im.convert("RGB"))  # grayscale models see gray as three equal channels
        x = to_tensor(arr, size, normalize)[None]
        with torch.no_grad():
            raw = module(x, torch.zeros(1, dtype=torch.long))
            if module.model.head.name == "wigner":
                rot = so3.readout(raw.float(), module.model.lmax, "hierarchical", level)[0][0]
            else:
                rot = module.model.head.to_rotation(raw)[0]
        out.append((path, rot, raw[0] if module.model.head.name == "wigner" else None))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m equipose.predict", description=__doc__)
    p.add_argument("images", nargs="+")
    p.add_argument("--ckpt", required=True)
    p.add_argument("--level", type=int, default=5, help="SO(3) HEALPix level of the readout")
    p.add_argument("--plots", default=".", help="folder for <image>_distribution.png")
    p.add_argument("--normalize", default="none", choices=["none", "imagenet"])
    a = p.parse_args(argv)
    for path, rot, raw in predict_images(a.images, a.ckpt, a.level, a.normalize):
        r64 = rot.double()
        q = so3.matrix_to_quaternion(r64)
        yxy = torch.rad2deg(torch.stack(so3.matrix_to_angles(r64)))
        zyz = torch.rad2deg(so3.matrix_to_euler_zyz(r64))
        print(f"{path}\n  rotation matrix:\n" + "\n".join("    " + " ".join(f"{v:+.4f}" for v in row) for row in r64.tolist()))
        print(f"  quaternion (w, x, y, z): {' '.join(f'{v:+.4f}' for v in q.tolist())}")
        print(f"  Euler Y-X-Y (deg): {' '.join(f'{v:+.2f}' for v in yxy.tolist())}   Z-Y-Z (deg): {' '.join(f'{v:+.2f}' for v in zyz.tolist())}")
        if raw is not None:
            os.makedirs(a.plots, exist_ok=True)
            probs = so3.grid_probabilities(raw[None].float(), 3)[0]
            png = os.path.join(a.plots, os.path.splitext(os.path.basename(path))[0] + "_distribution.png")
            close(plot_so3_distribution(probs, so3.so3_healpix_grid(3), path=png, title=os.path.basename(path)))
            print(f"  distribution plot: {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
