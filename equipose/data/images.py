"""Image decoding and conversion to model inputs, shared by every dataset."""

from __future__ import annotations

import io

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image, UnidentifiedImageError

__all__ = ["decode_image", "to_tensor", "NORMALIZATIONS", "IMAGENET_MEAN", "IMAGENET_STD"]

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
