"""EfficientNet-Lite0's ImageNet weights, checked offline on photos that scikit-image bundles,
and the backbone cut after k MBConv blocks."""

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from equipose.data.images import to_tensor
from equipose.nn import Backbone, PosePredictor
from equipose.nn.efficientnet_lite import efficientnet_lite0

skimage_data = pytest.importorskip("skimage.data", reason="scikit-image (dev extra) bundles the photos")


@pytest.fixture(scope="module")
def classifier():
    return efficientnet_lite0(pretrained=True).eval()


@pytest.mark.parametrize("photo,classes", [("chelsea", {285}), ("coffee", {967}), ("rocket", {657, 744})])
def test_pretrained_weights_recognise_imagenet_classes(classifier, photo, classes):
    # 285 Egyptian cat, 967 espresso, 657 missile / 744 projectile
    img = getattr(skimage_data, photo)()[..., :3]
    x = to_tensor(img, 224, "imagenet")[None]
    with torch.no_grad():
        p = torch.softmax(classifier(x), 1)[0]
    assert int(p.argmax()) in classes
    if photo != "rocket":
        assert float(p.max()) > 0.5


def test_the_backbone_is_the_classifier_cut_after_k_blocks(classifier):
    x = torch.randn(2, 3, 64, 64)
    b = Backbone("efficientnet_lite0", pretrained=True, image_size=64, stages=6).eval()
    assert (b.out_channels, b.feature_size) == (80, (4, 4))
    with torch.no_grad():
        ref = classifier._swish(classifier._bn0(classifier._conv_stem(x)))
        for block in classifier._blocks[:6]:
            ref = block(ref)
        assert torch.allclose(b(x), ref, atol=1e-5)
        assert torch.allclose(b(x[:, :1]), b(x[:, :1].expand(-1, 3, -1, -1)))  # gray = three equal channels
    assert Backbone("efficientnet_lite0", pretrained=False, image_size=64, stages=5).feature_size == (8, 8)
    with pytest.raises(ValueError, match="1..16"):
        Backbone("efficientnet_lite0", image_size=64, stages=17)


def test_the_predictor_trains_on_lite0_features():
    m = PosePredictor(backbone="efficientnet_lite0", pretrained=True, image_size=64, backbone_stages=6, channels=16, lmax=2,
                      mapper_options={"train_subset": None})
    raw = m(torch.randn(2, 3, 64, 64))
    raw.pow(2).mean().backward()
    assert m.backbone.body[0].weight.grad is not None and np.isfinite(raw.detach().numpy()).all()
    assert F.mse_loss(raw, torch.zeros_like(raw)).item() > 0


def test_folded_padding_is_the_packages_same_padding_forward_and_backward():
    """fold_symmetric_padding: the stride-1 convolutions pad inside the kernel; in float64 and in
    training mode (batch statistics) output and every gradient equal the package's network."""
    import copy

    from equipose.nn.efficientnet_lite import fold_symmetric_padding

    torch.manual_seed(0)
    net = efficientnet_lite0(pretrained=False, image_size=64).double().train()
    body = torch.nn.Sequential(net._conv_stem, net._bn0, net._swish, *net._blocks[:6])
    folded = copy.deepcopy(body)
    assert fold_symmetric_padding(folded) == 3  # blocks 1, 3 and 5: 3 × 3, 3 × 3, 5 × 5 at stride 1
    assert fold_symmetric_padding(folded) == 0  # nothing left to fold
    assert folded.state_dict().keys() == body.state_dict().keys()
    stride2 = [m for m in folded.modules() if isinstance(getattr(m, "static_padding", None), torch.nn.ZeroPad2d)]
    assert len(stride2) == 4 and all(tuple(m.stride) == (2, 2) for m in stride2)  # the stem and blocks 2, 4, 6 keep theirs
    x = torch.randn(3, 3, 64, 64, dtype=torch.float64)
    a, b = body(x), folded(x)
    assert torch.allclose(a, b, rtol=1e-12, atol=1e-12)
    a.pow(2).sum().backward()
    b.pow(2).sum().backward()
    for (name, p), q in zip(body.named_parameters(), folded.parameters()):
        assert torch.allclose(p.grad, q.grad, rtol=1e-10, atol=1e-12), name
    from equipose.nn.efficientnet_lite import unfold_symmetric_padding

    assert unfold_symmetric_padding(folded) == 3 and torch.allclose(folded(x), body(x), rtol=1e-12, atol=1e-12)
    assert [repr(m) for m in folded.modules()] == [repr(m) for m in body.modules()]  # the package's modules again
    lite = Backbone("efficientnet_lite0", pretrained=False, image_size=64, stages=6)
    assert not any(isinstance(getattr(m, "static_padding", None), torch.nn.ZeroPad2d) and tuple(m.stride) == (1, 1)
                   for m in lite.modules())  # the backbone folds its own
