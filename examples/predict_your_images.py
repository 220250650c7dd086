"""Predict the rotation of your own images with a trained checkpoint, in a few lines of Python.

    python examples/predict_your_images.py --ckpt runs/train/demo/<time>/checkpoints/last.ckpt photos/*.png

Prints each image's rotation (object-to-camera) and its Z-Y-Z Euler angles, and saves the image
beside its predicted SO(3) distribution into --plots (default: predictions/).
"""

import argparse
import os

import equipose


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("images", nargs="+")
    p.add_argument("--ckpt", required=True)
    p.add_argument("--plots", default="predictions")
    p.add_argument("--device", default="cpu")
    a = p.parse_args(argv)

    predictor = equipose.load(a.ckpt, device=a.device)  # the model, its readout and its input settings
    result = predictor.predict(a.images, batch_size=16, distribution=True)  # one batch after another
    os.makedirs(a.plots, exist_ok=True)
    for i, name in enumerate(result.names):
        print(name)
        print(result.rotations[i].numpy().round(4))
        print("  Euler Z-Y-Z (deg):", result.euler_zyz_deg[i].numpy().round(2))
        stem = os.path.splitext(os.path.basename(name))[0]
        predictor.plot(result, i, os.path.join(a.plots, f"{stem}_prediction.png"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
