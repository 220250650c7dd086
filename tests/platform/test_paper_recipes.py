"""The paper configurations with their own optimizer and learning rate: does eq. 1 (a sum over the
coefficients) under SGD 0.1 with Nesterov momentum overfit a handful of images?

Not from a from-scratch backbone (the only one available offline: torchvision's ImageNet weights
are a download): the loss is NaN after one or two steps. At the first step of
`modelnet10_resnet50` (32², batch 16) the gradient norm is 6.4× the weight norm in the ResNet and
0.06× in the SO(3) conv; lr 0.01 diverges too, lr 0.001 trains. The test is therefore a strict
expected failure: it pins the finding (docs/fidelity.md, "the paper's optimizer"), and it turns
red the day the paper recipe trains as the paper says, so that the finding is revisited."""

import pytest
import torch
from hydra.utils import instantiate

from equipose import so3
from equipose.data.label_frame import label_to_network
from equipose.platform.module import PoseModule

from .conftest import compose_cfg

PAPER_EXPERIMENTS = ["modelnet10_resnet50", "modelnet10_resnet101", "pascal_resnet101", "symsol1"]


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="SGD 0.1 on eq. 1's sum diverges from a from-scratch backbone (docs/fidelity.md)")
@pytest.mark.parametrize("experiment", PAPER_EXPERIMENTS)
def test_each_paper_experiment_overfits_a_handful_of_images_with_its_own_optimizer(experiment, tmp_path):
    cfg = compose_cfg("train", [f"experiment={experiment}", "image_size=32", "model.pretrained=false"], tmp_path, tmp_path)
    assert cfg.optimizer._target_ == "torch.optim.SGD" and cfg.optimizer.lr == 0.1 and cfg.optimizer.nesterov
    assert cfg.loss.weights == "paper" and cfg.loss.symmetric == "sample"
    torch.manual_seed(0)
    module = PoseModule(model=cfg.module.model, loss=cfg.module.loss, class_names=("a",),
                        readout={"method": "hierarchical", "level": 3})
    optimizer = instantiate(cfg.optimizer)(module.parameters())
    g = torch.Generator().manual_seed(1)
    images = torch.rand(4, 3, 32, 32, generator=g)
    labels = so3.random_rotations(4, generator=g)
    cls = torch.zeros(4, dtype=torch.long)
    module.train()
    losses = []
    for _ in range(60):
        optimizer.zero_grad()
        out = module.loss(module(images, cls), label_to_network(labels))
        out.loss.backward()
        optimizer.step()
        losses.append(out.loss.item())
    assert all(torch.isfinite(torch.tensor(losses)))
    # eq. 1 of a zero prediction is L + 1 = 7 with the paper's weights; the fit goes far below it
    assert min(losses[-5:]) < 0.1 * losses[0], losses[::10]
    with torch.no_grad():
        err = so3.geodesic_distance(module.predict_rotations(module(images, cls)), labels)
    assert torch.rad2deg(err).median() < 20, torch.rad2deg(err)
