"""The paper configurations with their own optimizer and learning rate (SGD 0.1, Nesterov momentum
0.9) take their first steps with a finite, falling loss, from a from-scratch backbone (the only
one available offline: torchvision's ImageNet weights are a download) at a size where the mapper
reads a real feature map (96²: a 3 × 3 map of the whole ResNet, not one pixel).

The reduction of eq. 1 they step on is what docs/fidelity.md reads from its measurement
(``python -m equipose.bench reductions``, docs/figures/reductions.png): ``batch_mean``, eq. 1 summed
over the 455 coefficients and averaged over the batch — finite and falling there with the
harmonic S² filter and the readout's weights, where the sum over the batch too diverges at step 3."""

import re

import pytest
import torch
from hydra.utils import instantiate

from equipose import so3
from equipose.data.label_frame import label_to_network
from equipose.platform.module import PoseModule

from .conftest import CONF, compose_cfg

# the two networks of the paper configurations, trained in the default suite; the others build one
# of them with the same optimizer and loss (test_every_paper_experiment_is_one_of_the_two_trained
# here) and train in the slow suite
TRAINED = ["modelnet10_resnet50", "modelnet10_resnet101"]
SAME_NETWORK = {"modelnet10_ablation": "modelnet10_resnet50", "modelnet10_fewshot": "modelnet10_resnet50",
                "symsol1": "modelnet10_resnet50", "symsol2": "modelnet10_resnet50", "pascal_resnet101": "modelnet10_resnet101"}
PAPER_EXPERIMENTS = [*TRAINED, *SAME_NETWORK]


def _documented_reduction() -> str:
    text = open(f"{CONF}/../docs/fidelity.md").read()
    m = re.search(r"The paper configurations step on eq\. 1 reduced as `loss\.reduction=(\w+)`", text)
    assert m, "docs/fidelity.md does not state the paper configurations' reduction"
    return m[1]


def _first_steps(experiment: str, tmp_path, steps: int, *overrides: str) -> tuple[list, float]:
    """The losses of ``steps`` SGD steps of the experiment's configuration on one batch of 16
    random 96² images, and how far the parameters moved (the largest |change|)."""
    cfg = compose_cfg("train", [f"experiment={experiment}", "image_size=96", "model.pretrained=false", *overrides],
                      tmp_path, tmp_path)
    assert cfg.optimizer._target_ == "torch.optim.SGD" and cfg.optimizer.lr == 0.1 and cfg.optimizer.nesterov
    assert cfg.optimizer.momentum == 0.9 and cfg.loss.symmetric == "sample"
    torch.manual_seed(0)
    module = PoseModule(model=cfg.module.model, loss=cfg.module.loss, class_names=("a",),
                        readout={"method": "hierarchical", "level": 2})
    assert module.model.backbone(torch.rand(1, 3, 96, 96)).shape[-2:] == (3, 3)  # the mapper reads a real map
    start = [p.detach().clone() for p in module.parameters()]
    optimizer = instantiate(cfg.optimizer)(module.parameters())
    g = torch.Generator().manual_seed(1)
    images = torch.rand(16, 3, 96, 96, generator=g)
    labels = label_to_network(so3.random_rotations(16, generator=g))
    cls = torch.zeros(16, dtype=torch.long)
    module.train()
    losses = []
    for _ in range(steps):
        optimizer.zero_grad()
        out = module.loss(module(images, cls), labels)
        out.loss.backward()
        optimizer.step()
        losses.append(out.loss.item())
    moved = max(float((p.detach() - q).abs().max()) for p, q in zip(module.parameters(), start))
    return losses, moved


@pytest.mark.parametrize("experiment", [*TRAINED, *(pytest.param(e, marks=pytest.mark.slow) for e in SAME_NETWORK)])
def test_each_paper_experiment_takes_its_first_steps_finite_and_bounded(experiment, tmp_path):
    """Batch 16 (the paper's is 64): the batch norm statistics of 4 images make SGD 0.1 blow up
    from scratch whatever the reduction does (measured: NaN at step 8 with batch 4). Over its
    first 10 steps from scratch the loss sits at its Ψ̂ ≈ 0 value (≈ M = 455) and moves by about
    1 %, a wander whose direction the thread count and the kernels decide; what these steps pin is
    that the configured reduction keeps it finite and bounded while the weights move (the `sum`
    reduction, below, diverges at step 3). That it falls is measured over 200 steps by
    ``python -m equipose.bench reductions`` (docs/fidelity.md)."""
    cfg = compose_cfg("train", [f"experiment={experiment}"], tmp_path, tmp_path)
    assert cfg.loss.reduction == _documented_reduction()
    losses, moved = _first_steps(experiment, tmp_path, 10)
    assert all(torch.isfinite(torch.tensor(losses))), losses
    assert max(losses) <= 1.02 * losses[0], losses  # no step grows it beyond the plateau's wander
    assert moved > 1e-3


def test_the_sum_reduction_fails_the_same_check(tmp_path):
    """The check above can fail: eq. 1 summed over the batch (16× the gradient) leaves the
    bound at step 2 and is NaN by step 4 (docs/fidelity.md's reductions figure)."""
    losses, _ = _first_steps(TRAINED[0], tmp_path, 4, "loss.reduction=sum")
    assert not all(torch.isfinite(torch.tensor(losses))) or max(losses) > 1.02 * losses[0], losses


@pytest.mark.parametrize("experiment", list(SAME_NETWORK))
def test_every_paper_experiment_is_one_of_the_two_trained_here(experiment, tmp_path):
    """Its network, loss and optimizer are those of the configuration it names in SAME_NETWORK
    (only its data, epochs and name differ), so the default suite's two trainings cover it."""
    from omegaconf import OmegaConf

    mine = compose_cfg("train", [f"experiment={experiment}"], tmp_path, tmp_path)
    theirs = compose_cfg("train", [f"experiment={SAME_NETWORK[experiment]}"], tmp_path, tmp_path)
    block = lambda c: {k: OmegaConf.to_container(c.module[k], resolve=True) for k in ("model", "loss")}  # noqa: E731
    opt = lambda c: OmegaConf.to_container(c.optimizer, resolve=True)  # noqa: E731
    a, b = block(mine), block(theirs)
    a["model"].pop("num_classes"), b["model"].pop("num_classes")
    assert a == b and opt(mine) == opt(theirs)


def test_the_bare_default_and_the_paper_recipe_reduce_as_documented(tmp_path):
    bare = compose_cfg("train", [], tmp_path, tmp_path)
    assert (bare.optimizer.lr, bare.loss.reduction) == (0.1, _documented_reduction())
    cfg = compose_cfg("train", ["experiment=modelnet10_resnet50"], tmp_path, tmp_path)
    module = PoseModule(model={**cfg.module.model, "backbone": "resnet18", "image_size": 32, "pretrained": False}, loss=cfg.module.loss,
                        class_names=("a",))
    assert module.loss.reduction == _documented_reduction()
