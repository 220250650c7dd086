import pytest
import torch
import torchvision
from torchvision.models.feature_extraction import create_feature_extractor

from equipose.nn import Backbone, pretrained_weights_path


def _torchvision_twin(name, seed, **kw):
    """torchvision's own model, initialised from the same seed (Backbone builds it the same way)."""
    torch.manual_seed(seed)
    return getattr(torchvision.models, name)(weights=None, **kw).eval()


@pytest.mark.parametrize("name,channels,size,stages", [("resnet18", 512, 64, 4), ("resnet18", 512, 96, 4), ("resnet34", 512, 64, 4),
                                                       ("resnet50", 2048, 64, 4), ("resnet50", 2048, 64, 2)])
def test_resnet_features_are_torchvisions_intermediate_features(name, channels, size, stages):
    torch.manual_seed(0)
    net = Backbone(name, image_size=size, stages=stages).eval()
    twin = create_feature_extractor(_torchvision_twin(name, 0), {f"layer{stages}": "out"})
    x = torch.randn(2, 3, size, size, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        out = net(x)
        torch.testing.assert_close(out, twin(x)["out"], rtol=0, atol=0)
    assert out.shape == (2, channels // 2 ** (4 - stages), *net.feature_size) and net.out_channels == channels // 2 ** (4 - stages)


def test_vit_features_are_torchvisions_patch_tokens():
    torch.manual_seed(0)
    net = Backbone("vit_b_16", image_size=64).eval()
    twin = create_feature_extractor(_torchvision_twin("vit_b_16", 0, image_size=64), {"encoder": "tokens"})
    x = torch.randn(1, 3, 64, 64, generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        out = net(x)
        tokens = twin(x)["tokens"][:, 1:]  # the class token dropped, 4 × 4 patches in row-major order
    assert out.shape == (1, 768, 4, 4)
    torch.testing.assert_close(out.flatten(2).transpose(1, 2), tokens, rtol=0, atol=0)


def test_resnet_224_and_grayscale():
    net = Backbone("resnet18").eval()
    assert net.feature_size == (7, 7)
    gray = torch.randn(1, 1, 224, 224)
    assert torch.allclose(net(gray), net(gray.expand(-1, 3, -1, -1)))


def test_pretrained_missing_weights_fail_clearly(tmp_path, monkeypatch):
    monkeypatch.setattr(torch.hub, "get_dir", lambda: str(tmp_path))
    expected = pretrained_weights_path("resnet18")
    assert expected.startswith(str(tmp_path)) and expected.endswith(".pth")
    with pytest.raises(FileNotFoundError) as err:
        Backbone("resnet18", pretrained=True)
    assert expected in str(err.value) and "pretrained=False" in str(err.value)


def test_bad_input():
    with pytest.raises(ValueError, match="backbone"):
        Backbone("resnet152")
    with pytest.raises(ValueError, match="image_size"):
        Backbone("vit_b_16", image_size=100)
    net = Backbone("resnet18")
    with pytest.raises(ValueError, match="images"):
        net(torch.randn(1, 4, 64, 64))


@pytest.mark.parametrize("name,stages,channels,size", [("resnet18", 1, 64, 16), ("resnet18", 2, 128, 8), ("resnet34", 3, 256, 4),
                                                       ("resnet50", 2, 512, 8), ("resnet18", 4, 512, 2)])
def test_resnet_truncated_to_fewer_stages(name, stages, channels, size):
    net = Backbone(name, image_size=64, stages=stages).eval()
    out = net(torch.randn(2, 1, 64, 64))
    assert out.shape == (2, channels, size, size)
    assert net.out_channels == channels and net.feature_size == (size, size)
    full = Backbone(name, image_size=64).eval()
    full.load_state_dict(net.state_dict(), strict=False)  # the kept stages are the full network's first ones
    x = torch.randn(1, 3, 64, 64)
    assert torch.allclose(full.body[: 4 + stages](x), net(x))


def test_stages_are_checked():
    with pytest.raises(ValueError, match="stages"):
        Backbone("resnet18", stages=0)
    with pytest.raises(ValueError, match="ResNet"):
        Backbone("vit_b_16", image_size=64, stages=2)
