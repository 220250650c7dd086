import itertools

import pytest
import torch

from torch import nn

from equipose import so3
from equipose.nn import (DENSITY_HEADS, HEADS, Backbone, DensityPredictor, EquivariantTrunk, PoseHead, PosePredictor,
                         SphericalMapper, build_predictor, predictor_defaults)
from equipose.nn.density_heads import build_density_head
from equipose.nn.losses import build_loss

SMALL = dict(backbone="resnet18", image_size=64, channels=16)


def test_default_is_the_paper_configuration():
    m = PosePredictor()
    assert m.backbone.name == "resnet50" and m.lmax == 6 and m.head.name == "wigner"
    assert m.reduce.out_channels == 512 and m.mapper.n_points == 104 and m.mapper.train_subset == 20
    assert m.trunk.s2_conv.f_out == 8 and m.trunk.activation.resolution == 10
    assert m.trunk.so3_conv.kernel_basis.shape == (168, 455)
    m.eval()
    x = torch.randn(1, 3, 224, 224)
    psi = m(x)
    assert psi.shape == (1, 455)
    assert m.encode_sphere(x).shape == (1, 512, 49)
    assert torch.allclose(m.sphere_to_wigner(m.encode_sphere(x)), psi)


@pytest.mark.parametrize("head,mapper,equivariant", list(itertools.product(HEADS, ["spherical", "mlp"], [True, False])))
def test_every_variant_shapes_and_gradients(head, mapper, equivariant):
    m = PosePredictor(**SMALL, head=head, mapper=mapper, equivariant=equivariant,
                      mapper_options={"train_subset": None} if mapper == "spherical" else {"hidden": 32})
    x = torch.randn(3, 3, 64, 64)
    rot = so3.random_rotations(3)
    raw = m(x)
    assert raw.shape == (3, m.head.out_dim)
    loss = build_loss("mse", m.head, level=1)
    loss(raw, rot).loss.backward()
    missing = [n for n, p in m.named_parameters() if p.grad is None or not torch.isfinite(p.grad).all()]
    assert not missing
    zero = [n for n, p in m.named_parameters() if p.grad.abs().sum() == 0]
    assert not zero, zero
    m.eval()
    with torch.no_grad():
        out = m(x)
    rot = so3.Readout("hierarchical", 2)(out)[0] if m.head.name == "wigner" else m.head.to_rotation(out)
    assert rot.shape == (3, 3, 3) and torch.allclose(rot @ rot.transpose(-1, -2), torch.eye(3).expand(3, 3, 3), atol=1e-4)


def test_parameter_counts():
    m = PosePredictor(**SMALL)
    trunk = sum(p.numel() for p in m.trunk.parameters())
    assert trunk == 16 * 8 * 49 + 8 * 1 * 168  # S² filter's 49 harmonic coefficients, SO(3) filter on 168 rotations
    spatial = PosePredictor(**SMALL, s2_filter="spatial")
    assert sum(p.numel() for p in spatial.trunk.parameters()) == 16 * 8 * 48 + 8 * 1 * 168  # S² filter on 48 points
    assert sum(p.numel() for p in m.mapper.parameters()) == 2 * 2 * 104  # Gaussian weights on the 2×2 map
    assert sum(p.numel() for p in m.reduce.parameters()) == 512 * 16 + 16
    rot6d = PosePredictor(**SMALL, head="rot6d")
    assert sum(p.numel() for p in rot6d.head.parameters()) == 455 * 6 + 6
    shallow = PosePredictor(**SMALL, backbone_stages=2)  # layer1..layer2: 128 channels, 8×8 map
    assert sum(p.numel() for p in shallow.mapper.parameters()) == 8 * 8 * 104
    assert sum(p.numel() for p in shallow.reduce.parameters()) == 128 * 16 + 16
    noneq = PosePredictor(**SMALL, equivariant=False)
    assert sum(p.numel() for p in noneq.trunk.parameters()) == (16 * 16 + 16) + (16 * 8 + 8) + (8 * 49 * 455 + 455)


def test_activation_and_class_embedding_options():
    for act in ("norm", "none"):
        assert PosePredictor(**SMALL, activation=act)(torch.randn(1, 3, 64, 64)).shape == (1, 455)
    m = PosePredictor(**SMALL, num_classes=10)
    assert m.reduce.in_channels == 512 + 10
    assert m(torch.randn(2, 1, 64, 64), cls=torch.tensor([0, 9])).shape == (2, 455)
    with pytest.raises(ValueError, match="cls"):
        m(torch.randn(2, 3, 64, 64))


def test_bad_input():
    m = PosePredictor(**SMALL)
    with pytest.raises(ValueError, match="images"):
        m(torch.randn(1, 3, 96, 96))
    with pytest.raises(ValueError, match="images"):
        m(torch.randn(1, 2, 64, 64))
    with pytest.raises(ValueError, match="head"):
        PosePredictor(**SMALL, head="matrix")
    with pytest.raises(ValueError, match="mapper"):
        PosePredictor(**SMALL, mapper="conv")
    with pytest.raises(ValueError, match="activation"):
        PosePredictor(**SMALL, activation="gelu")
    with pytest.raises(ValueError, match="lmax"):
        PosePredictor(**SMALL, lmax=-1)


def test_checkpoints_hold_parameters_not_derived_tables():
    m = PosePredictor(**SMALL)
    keys = m.state_dict().keys()
    assert not [k for k in keys if any(t in k for t in ("to_grid_matrix", "from_grid_matrix", "to_slots", "from_slots", "slot_index", "modes", "kernel_basis", "harmonics"))]
    clone = PosePredictor(**SMALL)
    clone.load_state_dict(m.state_dict())
    x = torch.randn(1, 3, 64, 64)
    m.eval(), clone.eval()
    assert torch.equal(m(x), clone(x))


@pytest.mark.parametrize("head", ["wigner", "rot6d", *DENSITY_HEADS])
def test_the_predictors_are_built_and_run_as_the_one_model_they_replace(head):
    # One model used to hold both kinds: backbone, 1×1 reduction, then the mapper → trunk → head
    # or, for a density head, the head alone. Built part by part in that order from one seed, it
    # has the predictors' weights and state-dict keys, and its forward pass gives their output.
    config = dict(backbone="resnet18", image_size=32, backbone_stages=2, channels=8, lmax=2, head=head,
                  mapper_options={"train_subset": None}, head_options={"hidden": 16} if head in DENSITY_HEADS else {})
    torch.manual_seed(0)
    model = build_predictor(**config)
    torch.manual_seed(0)
    parts = nn.Module()
    parts.backbone = Backbone("resnet18", image_size=32, stages=2)
    parts.reduce = nn.Conv2d(parts.backbone.out_channels, 8, kernel_size=1)
    if head in DENSITY_HEADS:
        parts.head = build_density_head(head, 8, hidden=16)
    else:
        parts.mapper = SphericalMapper(8, parts.backbone.feature_size, 2, train_subset=None)
        parts.trunk = EquivariantTrunk(8, 2)
        parts.head = PoseHead(head, 2)
    assert isinstance(model, DensityPredictor if head in DENSITY_HEADS else PosePredictor)
    ours, theirs = model.state_dict(), parts.state_dict()
    assert list(ours) == list(theirs) and all(torch.equal(ours[k], theirs[k]) for k in ours)
    model.eval(), parts.eval()
    x = torch.rand(2, 1, 32, 32, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        fmap = parts.reduce(parts.backbone(x))
        expected = parts.head(fmap if head in DENSITY_HEADS else parts.trunk(parts.mapper(fmap)))
        assert torch.equal(model(x), expected)


def test_predictor_defaults_are_the_signatures():
    defaults = predictor_defaults()
    import inspect

    for name, p in inspect.signature(PosePredictor).parameters.items():
        assert defaults[name] == (type(p.default) if p.default is not None else dict, p.default), name
    assert defaults["head_options"] == (dict, None) and list(defaults)[-1] == "head_options"
    # a model built from the defaults alone is the paper's PosePredictor
    assert type(build_predictor(**{k: d for k, (_, d) in defaults.items()})) is PosePredictor
