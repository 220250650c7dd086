"""The pose predictors: the paper's equivariant model with all its ablation variants, and the
peers' density models beside it.

:class:`PosePredictor` (the paper):
``images → Backbone → 1×1 conv (C′) → mapper → S² coefficients (B, C′, (L+1)²)
→ S2Conv (hidden channels) → SO(3) activation → SO(3) conv (1 channel) → Ψ (B, M) → head``.

:class:`DensityPredictor` (IPDF, matrix Fisher, rotation Laplace): the same backbone and 1×1
reduction, then the peers' head on the spatially averaged map — no mapper, no trunk.

:func:`build_predictor` builds either from one model configuration (``model.head`` decides);
:func:`predictor_defaults` lists that configuration's keys with their types and defaults (the
structured config ``model/schema`` is derived from it). Both predictors' heads follow
:class:`~equipose.nn.heads.RotationHead`, so that callers never ask which one they hold.

The default construction is the paper's configuration: ResNet-50, C′ = 512, L = 6, the
spherical mapper (HEALPix level 2 hemisphere, 20 random points in training), S2 conv to 8
channels with a global filter learned as its harmonic coefficients (image2sphere's), grid ReLU at resolution 10, SO(3) conv with a 22.5° local filter,
and the Wigner head (M = 455); pretraining is off by default (no weights are ever downloaded).
"""

from __future__ import annotations

import inspect
import math
import types
import typing

import torch
from torch import nn

from equipose import so3
from equipose.so3 import check_lmax

from .activations import SO3GridActivation, SO3NormActivation
from .backbones import Backbone
from .convolutions import S2Conv, SO3Conv
from .density_heads import DENSITY_HEADS, build_density_head
from .heads import PoseHead, RotationHead
from .mappers import MAPPERS, MLPMapper, SphericalMapper

__all__ = ["PosePredictor", "DensityPredictor", "build_predictor", "predictor_defaults", "EquivariantTrunk",
           "NonEquivariantTrunk", "ACTIVATIONS"]

ACTIVATIONS = ("grid_relu", "norm", "none")


class EquivariantTrunk(nn.Module):
    """S2Conv → activation → SO3Conv: (B, C′, (L+1)²) → (B, M). Exactly equivariant except
    for the grid activation (see :mod:`equipose.nn.activations`)."""

    def __init__(self, channels: int, lmax: int, hidden: int = 8, activation: str = "grid_relu",
                 activation_resolution: int = 10, s2_kernel_level: int = 1, so3_kernel_max_beta: float = math.pi / 8,
                 s2_filter: str = "harmonic"):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"`activation` must be one of {ACTIVATIONS}, got {activation!r}.")
        self.s2_conv = S2Conv(channels, hidden, lmax, filter=s2_filter, kernel_level=s2_kernel_level)
        if activation == "grid_relu":
            self.activation = SO3GridActivation(lmax, activation_resolution)
        elif activation == "norm":
            self.activation = SO3NormActivation(lmax)
        else:
            self.activation = nn.Identity()
        self.so3_conv = SO3Conv(hidden, 1, lmax, max_beta=so3_kernel_max_beta)

    def forward(self, coeffs: torch.Tensor) -> torch.Tensor:
        return self.so3_conv(self.activation(self.s2_conv(coeffs)))[:, 0]


class NonEquivariantTrunk(nn.Module):
    """The paper's "w.o. equivConv" ablation: two 1×1 convolutions with ReLU over the S²
    coefficients (channels mixed per coefficient), then a linear layer to M outputs.

    Shapes: (B, C′, (L+1)²) → (B, M).
    """

    def __init__(self, channels: int, lmax: int, hidden: int = 8):
        super().__init__()
        n = (lmax + 1) ** 2
        self.convs = nn.Sequential(nn.Conv1d(channels, channels, 1), nn.ReLU(), nn.Conv1d(channels, hidden, 1), nn.ReLU())
        self.linear = nn.Linear(hidden * n, so3.wigner_dim(lmax))

    def forward(self, coeffs: torch.Tensor) -> torch.Tensor:
        return self.linear(self.convs(coeffs).flatten(1))


class _ImageFeatures(nn.Module):
    """What both predictors share: backbone → optional one-hot class embedding → 1×1 reduction
    to C′ channels. Attributes ``backbone``, ``reduce`` (state-dict keys ``backbone.*``,
    ``reduce.*``), ``num_classes``, ``image_size``; subclasses add ``head``."""

    head: RotationHead

    def __init__(self, backbone: str, pretrained: bool, image_size: int, backbone_stages: int, channels: int,
                 num_classes: int):
        super().__init__()
        if isinstance(image_size, bool) or not isinstance(image_size, int) or image_size < 16:
            raise ValueError(f"`image_size` must be an integer ≥ 16 (the backbones halve it 2–5 times), got {image_size!r}.")
        if num_classes < 0:
            raise ValueError(f"`num_classes` must be ≥ 0, got {num_classes}.")
        self.backbone = Backbone(backbone, pretrained=pretrained, image_size=image_size, stages=backbone_stages)
        self.num_classes = num_classes
        self.reduce = nn.Conv2d(self.backbone.out_channels + num_classes, channels, kernel_size=1)
        self.image_size = image_size

    def features(self, images: torch.Tensor, cls: torch.Tensor | None = None) -> torch.Tensor:
        """Backbone feature map with the optional class embedding, reduced to C′ channels:
        images (B, 1 or 3, H, W) → (B, C′, h, w)."""
        if images.dim() != 4 or images.shape[1] not in (1, 3):
            raise ValueError(f"`images` must have shape (B, 1 or 3, H, W), got {tuple(images.shape)}.")
        if images.shape[-2:] != (self.image_size, self.image_size):
            raise ValueError(
                f"`images` must be {self.image_size}×{self.image_size} (the model's image_size), got "
                f"{tuple(images.shape[-2:])}."
            )
        fmap = self.backbone(images)
        if self.num_classes:
            if cls is None:
                raise ValueError("`cls` (class indices, shape (B,)) is required when num_classes > 0.")
            onehot = torch.nn.functional.one_hot(cls.long(), self.num_classes).to(fmap.dtype)
            fmap = torch.cat([fmap, onehot[:, :, None, None].expand(-1, -1, *fmap.shape[-2:])], dim=1)
        return self.reduce(fmap)


class PosePredictor(_ImageFeatures):
    """Image → Wigner-D coefficients (or another parametrization) of the object's rotation.

    Parameters
    ----------
    lmax : int
        Band limit L (paper 6; M = Σ (2l+1)²).
    image_size : int
        Square input size; the feature-map size follows.
    backbone : str
        ``resnet18|34|50|101``, ``vit_b_16`` or ``efficientnet_lite0``.
    backbone_stages : int
        ResNet stages kept (4 = the whole backbone, the paper; 2 keeps an 8 × 8 map at 64²).
    pretrained : bool
        ImageNet weights from the local torch hub cache (never downloaded).
    channels : int
        C′ of the 1×1 reduction (paper 512).
    mapper : {"spherical", "mlp"}
    mapper_options : dict, optional
        Keyword arguments of :class:`~equipose.nn.mappers.SphericalMapper` (level, max_beta,
        taper_beta, interpolation, sigma, coverage, train_subset, eval_subset, normalization)
        or of :class:`~equipose.nn.mappers.MLPMapper` (hidden).
    hidden : int
        SO(3) channels after the S2 convolution (paper 8).
    activation : {"grid_relu", "norm", "none"}
        Grid ReLU (paper), exactly equivariant norm activation, or none (linear trunk).
    activation_resolution : int
        e3nn SO(3) grid resolution of ``grid_relu``.
    s2_filter : {"harmonic", "spatial"}
        The S² convolution's filter (:class:`~equipose.nn.convolutions.S2Conv`): its (L+1)²
        harmonic coefficients per channel pair, kaiming-uniform (image2sphere's model, the
        default), or values at the 48 points of HEALPix level 1 projected onto the harmonics
        (rank 45 at L = 6; the project's runs before the harmonic filter).
    so3_kernel_max_beta : float
        Support of the SO(3) filter, radians (paper π/8 = 22.5°).
    equivariant : bool
        False replaces the equivariant trunk by :class:`NonEquivariantTrunk`.
    head : str
        Output parametrization (:data:`equipose.nn.heads.HEADS`). The peers' density heads are
        :class:`DensityPredictor`'s (:func:`build_predictor` picks the model by head).
    num_classes : int
        > 0 concatenates a one-hot class embedding to the backbone feature map (image2sphere);
        0 (default) is the paper's class-agnostic model.

    Notes
    -----
    The output is in the network's frame; :mod:`equipose.data.label_frame` converts rotations,
    and the head reads its output out (:meth:`~equipose.nn.heads.RotationHead.rotations`;
    ``PoseModule`` does both). Every argument is keyword-only.
    """

    is_density = False

    def __init__(
        self,
        *,
        lmax: int = 6,
        image_size: int = 224,
        backbone: str = "resnet50",
        backbone_stages: int = 4,
        pretrained: bool = False,
        channels: int = 512,
        mapper: str = "spherical",
        mapper_options: dict | None = None,
        hidden: int = 8,
        activation: str = "grid_relu",
        activation_resolution: int = 10,
        s2_filter: str = "harmonic",
        so3_kernel_max_beta: float = math.pi / 8,
        equivariant: bool = True,
        head: str = "wigner",
        num_classes: int = 0,
    ):
        lmax = check_lmax(lmax)
        if lmax < 1:
            raise ValueError(f"`lmax` must be ≥ 1, got {lmax}: at L = 0 Ψ is the constant D⁰, every rotation scores the "
                             f"same and every prediction would be one rotation.")
        if mapper not in MAPPERS:
            raise ValueError(f"`mapper` must be one of {MAPPERS}, got {mapper!r}.")
        if head in DENSITY_HEADS:
            raise ValueError(f"the {head!r} head sits on the pooled feature map, not on the equivariant trunk: build it with "
                             f"DensityPredictor(head={head!r}) or build_predictor(head={head!r}).")
        super().__init__(backbone, pretrained, image_size, backbone_stages, channels, num_classes)
        self.lmax = lmax
        options = dict(mapper_options or {})
        if mapper == "spherical":
            self.mapper = SphericalMapper(channels, self.backbone.feature_size, lmax, **options)
        else:
            self.mapper = MLPMapper(channels, lmax, **options)
        if equivariant:
            self.trunk = EquivariantTrunk(channels, lmax, hidden, activation, activation_resolution,
                                          so3_kernel_max_beta=so3_kernel_max_beta, s2_filter=s2_filter)
        else:
            self.trunk = NonEquivariantTrunk(channels, lmax, hidden)
        self.head = PoseHead(head, lmax)

    def encode_sphere(self, images: torch.Tensor, cls: torch.Tensor | None = None) -> torch.Tensor:
        """Images (B, C, H, W) → S² harmonic coefficients (B, C′, (L+1)²)."""
        return self.mapper(self.features(images, cls))

    def sphere_to_wigner(self, coeffs: torch.Tensor) -> torch.Tensor:
        """S² coefficients (B, C′, (L+1)²) → SO(3) coefficients Ψ (B, M) (the trunk alone)."""
        return self.trunk(coeffs)

    def forward(self, images: torch.Tensor, cls: torch.Tensor | None = None) -> torch.Tensor:
        """Images → the head's raw output: Ψ (B, M) for the Wigner head, (B, k) otherwise."""
        return self.head(self.sphere_to_wigner(self.encode_sphere(images, cls)))


ENCODER_KEYS = ("image_size", "backbone", "backbone_stages", "pretrained", "channels", "num_classes")
"""The keys :class:`DensityPredictor` shares with :class:`PosePredictor` (the image encoder)."""


class DensityPredictor(_ImageFeatures):
    """The peers' models: image → the raw output of a density head (IPDF, matrix Fisher,
    rotation Laplace) on the spatially averaged reduced feature map.

    Parameters
    ----------
    head : {"ipdf", "fisher", "laplace"}
        :data:`equipose.nn.density_heads.DENSITY_HEADS`.
    head_options : dict, optional
        Keyword arguments of the density head (``hidden``; IPDF ``layers``, ``frequencies``).
    **encoder
        The image encoder, as :class:`PosePredictor` takes it (:data:`ENCODER_KEYS`:
        ``image_size``, ``backbone``, ``backbone_stages``, ``pretrained``, ``channels``,
        ``num_classes``), with :class:`PosePredictor`'s defaults.

    Notes
    -----
    State-dict keys ``backbone.*``, ``reduce.*``, ``head.*``. The head's rotations and densities
    are in the network's frame (:mod:`equipose.data.label_frame`).
    """

    is_density = True

    def __init__(self, head: str = "ipdf", head_options: dict | None = None, **encoder):
        unknown = sorted(set(encoder) - set(ENCODER_KEYS))
        if unknown:
            raise TypeError(f"DensityPredictor got unexpected keyword arguments {unknown}; the encoder takes {ENCODER_KEYS}.")
        if head not in DENSITY_HEADS:
            raise ValueError(f"`head` must be one of {DENSITY_HEADS} for DensityPredictor, got {head!r} "
                             f"(the parametrizations of the equivariant trunk are PosePredictor's).")
        defaults = predictor_defaults()
        options = {k: encoder.get(k, defaults[k][1]) for k in ENCODER_KEYS}
        super().__init__(options["backbone"], options["pretrained"], options["image_size"], options["backbone_stages"],
                         options["channels"], options["num_classes"])
        self.head = build_density_head(head, options["channels"], **dict(head_options or {}))

    def forward(self, images: torch.Tensor, cls: torch.Tensor | None = None) -> torch.Tensor:
        """Images → the density head's raw output (B, k)."""
        return self.head(self.features(images, cls))


def predictor_defaults() -> dict[str, tuple[type, object]]:
    """Every key of a model configuration with its type and default, in order:
    :class:`PosePredictor`'s signature, then :class:`DensityPredictor`'s ``head_options``
    (``dict | None`` is typed ``dict``, its default ``None`` meaning ``{}``)."""
    out = {}
    for fn in (PosePredictor.__init__, DensityPredictor.__init__):
        hints = typing.get_type_hints(fn)
        for name, p in inspect.signature(fn).parameters.items():
            if name in out or p.default is p.empty:
                continue
            kind = hints[name]
            if typing.get_origin(kind) in (typing.Union, types.UnionType):
                kind = next(a for a in typing.get_args(kind) if a is not type(None))
            out[name] = (kind, p.default)
    return out


def build_predictor(head: str = "wigner", head_options: dict | None = None, **options) -> nn.Module:
    """The predictor of a model configuration (keys: :func:`predictor_defaults`):
    :class:`DensityPredictor` for the density heads (which use the encoder's keys and
    ``head_options``; the mapper's and trunk's keys are not built), :class:`PosePredictor`
    otherwise (which takes no ``head_options``)."""
    if head in DENSITY_HEADS:
        return DensityPredictor(head, head_options, **{k: v for k, v in options.items() if k in ENCODER_KEYS})
    if head_options:
        raise ValueError(f"`head_options` are for the density heads {DENSITY_HEADS}; head {head!r} takes none, "
                         f"got {dict(head_options)}.")
    return PosePredictor(head=head, **options)
