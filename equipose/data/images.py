"""Image decoding and conversion to model inputs, shared by every dataset."""

from __future__ import annotations

import io

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image, UnidentifiedImageError

__all__ = ["decode_image", "load_image", "to_tensor", "NORMALIZATIONS", "IMAGENET_MEAN", "IMAGENET_STD", "MIN_IMAGE_SIDE"]

MIN_IMAGE_SIDE = 16  # pixels a side below which load_image refuses a file

NORMALIZATIONS = ("none", "imagenet")
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)


def decode_image(data: bytes, key: str, mode: str = "L") -> np.ndarray:
    """Decode JPEG/PNG bytes to uint8 (H, W) for ``mode="L"`` or (H, W, 3) for ``"RGB"``.

    Raises ``ValueError`` naming ``key`` when the bytes are not a readable image.
    """
    try:
        with Image.open(io.BytesIO(data)) as im:
            return np.array(im.convert(mode))
    except (UnidentifiedImageError, OSError, SyntaxError) as err:
        raise ValueError(f"image {key!r} is corrupt or not an image ({err}).") from err


def to_tensor(image: np.ndarray, size: int | None = None, normalize: str = "none", channels: int | None = None) -> torch.Tensor:
    """uint8 (H, W) or (H, W, C) → float (C, size, size) in [0, 1], optionally normalised.

    Parameters
    ----------
    image : np.ndarray
        uint8 image.
    size : int, optional
        Square output size (bilinear, antialiased); ``None`` keeps the size.
    normalize : {"none", "imagenet"}
        ImageNet mean/std (for pretrained backbones); grayscale is expanded to 3 channels first.
    channels : int, optional
        1 or 3; grayscale is expanded to 3 when asked (or when normalising with ImageNet).
    """
    if normalize not in NORMALIZATIONS:
        raise ValueError(f"`normalize` must be one of {NORMALIZATIONS}, got {normalize!r}.")
    x = torch.from_numpy(np.ascontiguousarray(image))
    x = x[None] if x.dim() == 2 else x.permute(2, 0, 1)
    x = x.float().div_(255.0)
    if size is not None and tuple(x.shape[-2:]) != (size, size):
        x = F.interpolate(x[None], size=(size, size), mode="bilinear", antialias=True, align_corners=False)[0]
    want = channels or (3 if normalize == "imagenet" else x.shape[0])
    if want == 3 and x.shape[0] == 1:
        x = x.expand(3, -1, -1).contiguous()
    if normalize == "imagenet":
        mean = torch.tensor(IMAGENET_MEAN)[:, None, None]
        std = torch.tensor(IMAGENET_STD)[:, None, None]
        x = (x - mean) / std
    return x


def load_image(path: str, mode: str = "RGB") -> np.ndarray:
    """uint8 (H, W) for ``mode="L"`` or (H, W, 3) for ``"RGB"``: 16-bit images scaled to 8 bits,
    transparency composited on black (the rendered sets' background); a ``ValueError`` naming the
    file for non-images, truncated files and images under :data:`MIN_IMAGE_SIDE` pixels."""
    try:
        with Image.open(path) as im:
            im.load()
            if im.mode in ("I;16", "I;16B", "I;16L", "I"):
                arr = np.asarray(im, dtype=np.float64)
                peak = 65535.0 if im.mode.startswith("I;16") or arr.max() > 255 else 255.0
                im = Image.fromarray(np.clip(np.round(arr * 255.0 / peak), 0, 255).astype(np.uint8), "L")
            if im.mode in ("RGBA", "LA", "PA") or (im.mode == "P" and "transparency" in im.info):
                rgba = im.convert("RGBA")
                black = Image.new("RGBA", rgba.size, (0, 0, 0, 255))
                im = Image.alpha_composite(black, rgba)
            arr = np.array(im.convert(mode))
    except Image.DecompressionBombError as err:  # a file far larger than any photo: refused, the others go on
        raise ValueError(f"{path} is too large to be read as an image ({err}); scale it down first.") from err
    except (UnidentifiedImageError, OSError, SyntaxError) as err:
        raise ValueError(f"{path} is not a readable image ({err}).") from err
    if min(arr.shape[:2]) < MIN_IMAGE_SIDE:
        raise ValueError(f"{path} is {arr.shape[1]}×{arr.shape[0]} pixels; images need at least "
                         f"{MIN_IMAGE_SIDE} pixels per side.")
    return arr
