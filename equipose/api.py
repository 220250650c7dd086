"""The Python API: load a trained checkpoint and predict the rotation of a batch of images.

    import equipose
    predictor = equipose.load("runs/train/demo/<time>/checkpoints/last.ckpt")
    result = predictor.predict(["photo1.png", "photo2.jpg"], batch_size=32)
    result.rotations          # (N, 3, 3) object-to-camera rotation matrices
    predictor.plot(result, 0, "photo1_prediction.png")

Images are fed as in training: the checkpoint's image size, channels and normalisation
(grayscale models see the image in gray). Rotations are **object-to-camera** (the label frame of
every dataset, :mod:`equipose.data.label_frame`) and equal
:meth:`~equipose.platform.module.PoseModule.predict_rotations` on the same input.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from equipose import so3
from equipose.data.images import load_image, to_tensor

__all__ = ["load", "Predictor", "Prediction"]


@dataclass
class Prediction:
    """The predictions of :meth:`Predictor.predict`, one row per image, in input order.

    Attributes
    ----------
    rotations : torch.Tensor
        (N, 3, 3) float32, object-to-camera.
    raw : torch.Tensor
        (N, k): the head's own output (``parametrization``: the Wigner-D coefficients Ψ of the flat
        layout, M = Σ_l (2l+1)², for ``wigner``; a quaternion, Euler angles, … for the ablation heads).
    parametrization : str
        The head's name (``wigner``, ``euler``, ``quaternion``, ``axis_angle``, ``rotmat``, ``rot6d``,
        ``ipdf``, ``fisher``, ``laplace``).
    names : list of str
        Each image's name (its path, or ``image <i>`` for an array, tensor or PIL image).
    probabilities, grid : torch.Tensor or None
        With ``distribution=True``: (N, G) probabilities on the SO(3) HEALPix grid of the
        requested level and the grid's (G, 3, 3) rotations (object-to-camera).
    inputs : list of numpy.ndarray
        The uint8 images as read (before resizing), for plotting.
    cls : str or None
        The class given to a model with a class embedding.
    """

    rotations: torch.Tensor
    raw: torch.Tensor
    parametrization: str
    names: list
    probabilities: torch.Tensor | None = None
    grid: torch.Tensor | None = None
    inputs: list = field(default_factory=list, repr=False)
    cls: str | None = None

    def __len__(self) -> int:
        return self.rotations.shape[0]

    @property
    def quaternions(self) -> torch.Tensor:
        """(N, 4) scalar-first (w, x, y, z), float64."""
        return so3.matrix_to_quaternion(self.rotations.double())

    @property
    def euler_yxy_deg(self) -> torch.Tensor:
        """(N, 3) e3nn's Y-X-Y angles (α, β, γ) in degrees, float64."""
        return torch.rad2deg(torch.stack(so3.matrix_to_angles(self.rotations.double()), -1))

    @property
    def euler_zyz_deg(self) -> torch.Tensor:
        """(N, 3) Z-Y-Z angles in degrees (the paper's convention), float64."""
        return torch.rad2deg(so3.matrix_to_euler_zyz(self.rotations.double()))


def _as_array(image, mode: str) -> np.ndarray:
    """uint8 (H, W) (``mode="L"``) or (H, W, 3) of a path, PIL image, numpy array or tensor: a
    tensor is (C, H, W) or (H, W), float in [0, 1] or uint8; an array (H, W[, C])."""
    from PIL import Image

    if isinstance(image, str) or hasattr(image, "__fspath__"):
        return load_image(str(image), mode)
    if isinstance(image, Image.Image):
        return np.array(image.convert(mode))
    if isinstance(image, torch.Tensor):
        t = image.detach().cpu()
        if t.dim() == 3:
            t = t.permute(1, 2, 0)
        arr = (t.clamp(0, 1) * 255).round().to(torch.uint8).numpy() if t.is_floating_point() else t.to(torch.uint8).numpy()
    else:
        arr = np.asarray(image)
        if arr.dtype != np.uint8:
            arr = np.clip(np.round(arr * 255.0), 0, 255).astype(np.uint8) if np.issubdtype(arr.dtype, np.floating) else arr.astype(np.uint8)
    if arr.ndim == 3 and arr.shape[2] == 1:
        arr = arr[..., 0]
    if arr.ndim not in (2, 3) or (arr.ndim == 3 and arr.shape[2] not in (3, 4)):
        raise ValueError(f"an image must be (H, W), (H, W, 3) or a (C, H, W) tensor with 1 or 3 channels; got {arr.shape}.")
    return np.array(Image.fromarray(arr).convert(mode))


class Predictor:
    """A trained model ready to predict: :func:`load` builds it from a checkpoint.

    Parameters
    ----------
    module : equipose.platform.module.PoseModule
        The trained module (in eval mode).
    device : str or torch.device
    """

    def __init__(self, module, device="cpu"):
        self.module = module.eval()
        self.device = torch.device(device)
        self.module.to(self.device)

    @property
    def class_names(self) -> tuple:
        return tuple(self.module.class_names)

    @property
    def image_size(self) -> int:
        return int(self.module.model.image_size)

    @property
    def parametrization(self) -> str:
        return str(self.module.hparams["model"].get("head", "wigner"))

    def preprocess(self, images) -> tuple[torch.Tensor, list]:
        """(N, C, S, S) network inputs and the uint8 images they came from."""
        mode = self.module.data.get("image_mode", "RGB")
        arrays = [_as_array(im, mode) for im in images]
        normalize, channels = self.module.data.get("normalize", "none"), self.module.data.get("channels")
        return torch.stack([to_tensor(a, self.image_size, normalize, channels) for a in arrays]), arrays

    def class_index(self, cls: str | None, n: int = 1, option: str = "cls=") -> torch.Tensor:
        """(n,) class indices of ``cls`` for the model's class embedding (zeros without one).

        Raises
        ------
        ValueError
            A model with a class embedding given no class, or a class it does not know; the
            message names the argument as ``option`` spells it (``cls=``, the CLI's ``--cls ``).
        """
        if cls is None:
            if self.module.model.num_classes:
                raise ValueError(f"this model has a class embedding: pass {option}NAME, one of {list(self.class_names)}.")
            return torch.zeros(n, dtype=torch.long)
        if cls not in self.class_names:
            raise ValueError(f"{option}{cls!r} is not a class of this model; choose one of {list(self.class_names)}.")
        return torch.full((n,), self.class_names.index(cls), dtype=torch.long)

    def predict(self, images, batch_size: int = 32, device=None, cls: str | None = None, distribution: bool = False,
                level: int = 3) -> Prediction:
        """The rotation of each image.

        Parameters
        ----------
        images : sequence, or one image
            Paths, PIL images, uint8 or float numpy arrays (H, W[, C]), or tensors (C, H, W) in
            [0, 1]; a (B, C, H, W) tensor is a batch.
        batch_size : int
            Images per forward pass.
        device : str or torch.device, optional
            Where to run (default: the predictor's); the predictor moves there.
        cls : str, optional
            The class, for a model with a class embedding.
        distribution : bool
            Also return the probabilities on the SO(3) HEALPix grid of ``level`` (heads with a
            distribution: every one but the plain regression heads).
        level : int
            That grid's level (72·8^level rotations).

        Raises
        ------
        ValueError
            An unreadable image (naming it), a class the model does not know, or a model without a
            distribution asked for one.
        """
        if isinstance(images, torch.Tensor) and images.dim() == 4:
            images = list(images)
        elif isinstance(images, (str, np.ndarray, torch.Tensor)) or hasattr(images, "convert") or hasattr(images, "__fspath__"):
            images = [images]
        images = list(images)
        if not images:
            raise ValueError("predict: no image given.")
        if batch_size < 1:
            raise ValueError(f"batch_size must be a positive integer, got {batch_size}.")
        if distribution and not self.module.has_distribution:
            raise ValueError(f"the {self.parametrization} head predicts no distribution; call predict without distribution=True.")
        if device is not None:
            self.device = torch.device(device)
            self.module.to(self.device)
        names = [str(im) if isinstance(im, str) or hasattr(im, "__fspath__") else f"image {i}" for i, im in enumerate(images)]
        raws, rots, probs, grid, inputs = [], [], [], None, []
        for start in range(0, len(images), batch_size):
            x, arrays = self.preprocess(images[start:start + batch_size])
            inputs.extend(arrays)
            index = self.class_index(cls, x.shape[0]).to(self.device)
            with torch.no_grad():
                raw = self.module(x.to(self.device), index)
                rots.append(self.module.predict_rotations(raw).cpu())
                raws.append(raw.float().cpu())
                if distribution:
                    p, grid = self.module.distribution(raw, level)
                    probs.append(p.cpu())
        return Prediction(torch.cat(rots).float(), torch.cat(raws), self.parametrization, names,
                          torch.cat(probs) if distribution else None, None if grid is None else grid.cpu(), inputs, cls)

    def plot(self, prediction: Prediction, i: int = 0, path: str | None = None, level: int = 3):
        """The figure of image ``i``: the image beside its SO(3) distribution (Mollweide of the
        first two Euler angles, colour = the third) with the prediction marked; saved to ``path``
        where given. A prediction made without ``distribution=True`` has it computed for that
        image at ``level``. Returns the matplotlib figure."""
        from equipose.platform.plots import plot_prediction

        probs, grid = prediction.probabilities, prediction.grid
        if probs is None and self.module.has_distribution:
            again = self.predict([prediction.inputs[i]], cls=prediction.cls, distribution=True, level=level)
            probs, grid, row = again.probabilities, again.grid, 0
        else:
            row = i
        return plot_prediction(prediction.inputs[i], None if probs is None else probs[row], grid, prediction.rotations[i], path,
                               prediction.names[i])


def load(checkpoint: str, device="cpu", readout: dict | None = None) -> Predictor:
    """A :class:`Predictor` from a Lightning checkpoint of equipose (``runs/.../checkpoints/*.ckpt``).

    Parameters
    ----------
    checkpoint : str
    device : str or torch.device
    readout : dict, optional
        Readout settings that replace the checkpoint's (``{"method": "flat", "level": 4}``; the
        others stay the checkpoint's).

    Raises
    ------
    FileNotFoundError, ValueError
        No such checkpoint, or one whose weights do not fit its hyperparameters (naming it).
    """
    import os

    from equipose.platform.checkpoints import load_module, read_checkpoint

    if not os.path.isfile(checkpoint):
        raise FileNotFoundError(f"checkpoint {checkpoint} does not exist.")
    contents = read_checkpoint(checkpoint)
    if readout:
        readout = {**so3.Readout(**(contents["hyper_parameters"].get("readout") or {})).config(), **readout}
    module = load_module(checkpoint, contents, **({"readout": readout} if readout else {}))
    return Predictor(module, device)
