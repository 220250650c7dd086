import math

import pytest
import torch

from equipose import so3
from equipose.platform.module import PoseModule

MODEL = dict(backbone="resnet18", image_size=32, channels=8, lmax=4)


def _module(**kw):
    return PoseModule(model={**MODEL, **kw.pop("model", {})}, loss={"name": "mse"}, class_names=("a",),
                      readout=kw.pop("readout", {"method": "hierarchical", "level": 3}), **kw)


def test_trains_on_the_transpose_and_predicts_in_the_label_frame():
    rot = so3.random_rotations(4, generator=torch.Generator().manual_seed(0))
    module = _module()
    psi = so3.flat_wigner(rot.transpose(-1, -2), 4)  # what a perfect network outputs (network frame)
    assert module.loss(psi, rot.transpose(-1, -2)).loss < 1e-6  # ... is what training asks of it
    got = module.predict_rotations(psi)
    assert (torch.rad2deg(so3.geodesic_distance(got, rot)) < so3.so3_healpix_resolution_deg(3)).all()
    # the untransposed readout would be far off
    assert (torch.rad2deg(so3.geodesic_distance(got.transpose(-1, -2), rot)) > 5).any()


def test_non_wigner_heads_decode_through_the_same_frame():
    rot = so3.random_rotations(3, generator=torch.Generator().manual_seed(2))
    module = _module(model={"head": "rot6d"})
    raw = module.model.head.target(rot.transpose(-1, -2))
    assert torch.allclose(module.predict_rotations(raw), rot, atol=1e-5)
    with pytest.raises(ValueError, match="no distribution"):
        module.distribution(raw, 2)
    with pytest.raises(ValueError, match="log-likelihood"):
        module.log_likelihood(raw, rot, 2)


def test_distribution_grid_is_in_the_label_frame_and_peaks_at_the_label():
    rot = so3.random_rotations(2, generator=torch.Generator().manual_seed(5))
    module = _module()
    psi = 3 * so3.flat_wigner(rot.transpose(-1, -2), 4)
    probs, grid = module.distribution(psi, 2)
    assert probs.shape == (2, so3.so3_healpix_size(2)) and torch.allclose(probs.sum(1), torch.ones(2))
    mode = grid[probs.argmax(1)]
    assert (torch.rad2deg(so3.geodesic_distance(mode, rot)) <= so3.so3_healpix_resolution_deg(2)).all()
    # log-likelihood of the label equals that of the network's rotation on the raw grid
    ll = module.log_likelihood(psi, rot, 2)
    assert torch.allclose(ll, so3.log_likelihood(psi, rot.transpose(-1, -2), 2))
    assert (ll > so3.log_likelihood(psi, so3.random_rotations(2, generator=torch.Generator().manual_seed(9)), 2)).all()


def test_flat_readout_on_a_configured_grid_is_built_once():
    module = _module(readout={"method": "flat", "level": 2, "grid": "fibonacci", "grid_size": 20000})
    rot = so3.random_rotations(4, generator=torch.Generator().manual_seed(1))
    got = module.predict_rotations(so3.flat_wigner(rot.transpose(-1, -2), 4))
    assert (torch.rad2deg(so3.geodesic_distance(got, rot)) <= so3.so3_resolution_deg(20000)).all()
    grid = module.readout.grid("cpu")
    assert len(grid) == 20000 and module.readout.grid("cpu") is grid


@pytest.mark.parametrize("readout,match", [({"level": 9}, "readout.level"), ({"method": "argmax"}, "readout.method"),
                                           ({"method": "hierarchical", "grid": "random"}, "readout.grid"),
                                           ({"grid": "voronoi"}, "readout.grid"), ({"top_k": 2}, "readout.top_k")])
def test_bad_readouts_fail_at_construction(readout, match):
    with pytest.raises(ValueError, match=match):
        _module(readout=readout)


def test_random_grid_defaults_to_the_healpix_size_of_its_level():
    r = so3.Readout("flat", 1, grid="random", grid_seed=3)
    assert len(r.grid()) == so3.so3_healpix_size(1) and r.config()["grid_seed"] == 3
    assert math.isclose(r.grid().resolution_deg, so3.so3_resolution_deg(576))


@pytest.mark.parametrize("grid", ["healpix", "fibonacci"])
def test_flat_readout_with_the_cached_grid_matrix_returns_the_same_cells(grid):
    psi = so3.flat_wigner(so3.random_rotations(6, generator=torch.Generator().manual_seed(4)), 4) + 0.3 * torch.randn(6, 165)
    streamed = so3.Readout("flat", 2, grid=grid)(psi)
    cached_readout = so3.Readout("flat", 2, grid=grid, cache_wigner=True)
    cached = cached_readout(psi)
    assert torch.equal(streamed[0], cached[0]) and torch.allclose(streamed[1], cached[1], atol=1e-4)
    assert cached_readout._wigner[1].shape == (so3.so3_healpix_size(2), 165)


def test_a_half_precision_grid_matrix_returns_the_float32_cells():
    rot = so3.random_rotations(32, generator=torch.Generator().manual_seed(11))
    psi = so3.flat_wigner(rot, 4) + 0.1 * torch.randn(32, 165, generator=torch.Generator().manual_seed(12))
    full = so3.Readout("flat", 2, cache_wigner=True)
    half = so3.Readout("flat", 2, cache_wigner=True, cache_dtype="float16")
    a, b = full(psi), half(psi)
    assert half._wigner[1].dtype == torch.float16 and half._wigner[1].element_size() * 2 == full._wigner[1].element_size()
    assert torch.equal(a[0], b[0]) and torch.allclose(a[1], b[1], rtol=2e-3)
    with pytest.raises(ValueError, match="readout.cache_dtype"):
        so3.Readout("flat", 2, cache_dtype="int8")


@pytest.mark.parametrize("head", ["fisher", "laplace"])
def test_matrix_density_methods_predict_their_mode_and_exact_log_likelihood(head):
    rot = so3.random_rotations(3, generator=torch.Generator().manual_seed(7))
    module = PoseModule(model={**MODEL, "head": head}, loss={"name": "nll"}, class_names=("a",))
    a = 20 * rot.transpose(-1, -2)  # concentrated at the network-frame truth
    raw = a.flatten(1)
    torch.testing.assert_close(module.predict_rotations(raw), rot, atol=1e-5, rtol=0)  # back in the label frame
    fn = so3.matrix_fisher_log_density if head == "fisher" else so3.rotation_laplace_log_density
    torch.testing.assert_close(module.log_likelihood(raw, rot, 2), fn(a, rot.transpose(-1, -2)))
    probs, grid = module.distribution(raw, 2)
    torch.testing.assert_close(probs.sum(1), torch.ones(3))
    best = grid[probs.argmax(1)]
    assert (torch.rad2deg(so3.geodesic_distance(best, rot)) < so3.so3_healpix_resolution_deg(2)).all()


def test_ipdf_log_likelihood_is_the_nearest_cell_density():
    torch.manual_seed(0)
    module = PoseModule(model={**MODEL, "head": "ipdf", "head_options": {"hidden": 16}}, loss={"name": "nll", "samples": 8},
                        class_names=("a",), readout={"method": "hierarchical", "level": 2})
    raw = torch.randn(2, 16)
    rot = so3.random_rotations(2, generator=torch.Generator().manual_seed(1))
    grid = so3.so3_healpix_grid(2)
    log_p = module.model.head.grid_log_density(raw, grid)
    nearest = so3.so3_healpix_nearest(rot.transpose(-1, -2), 2)
    torch.testing.assert_close(module.log_likelihood(raw, rot, 2), log_p.gather(1, nearest[:, None])[:, 0])
    assert module.has_distribution and module.predict_rotations(raw).shape == (2, 3, 3)


def test_compile_turns_on_when_fitting_starts_and_keeps_the_checkpoint_keys(monkeypatch):
    import equipose.platform.module as module_lib

    compiled = []
    monkeypatch.setattr(module_lib, "compile_in_place", lambda model: compiled.append(model) or model)
    module = _module(compile=True)
    module.setup("test")
    assert compiled == []  # evaluation and prediction stay eager
    module.setup("fit")
    assert compiled == [module.model]
    plain = _module()
    plain.setup("fit")
    assert len(compiled) == 1  # compile=false (the default) does not


def test_the_compiled_predictor_traces_and_gives_the_eager_numbers():
    from equipose.platform.module import compile_in_place

    torch.manual_seed(0)
    module = _module().eval()
    x = torch.randn(2, 1, 32, 32)
    eager = module(x)
    keys = list(module.state_dict())
    compile_in_place(module.model, backend="eager")  # TorchDynamo's tracing, without Inductor's C++ build
    torch.testing.assert_close(module(x), eager)
    assert list(module.state_dict()) == keys


def test_a_part_that_fails_to_compile_runs_eagerly(caplog):
    from equipose.platform.module import compile_in_place

    def broken_backend(gm, example_inputs):
        raise RuntimeError("backend cannot build this graph")

    torch.manual_seed(0)
    module = _module().eval()
    x = torch.randn(2, 1, 32, 32)
    eager = module(x)
    from torch import _dynamo

    _dynamo.reset()
    compile_in_place(module.model, backend=broken_backend)
    with caplog.at_level("WARNING"):
        torch.testing.assert_close(module(x), eager)
    assert "backend cannot build this graph" in caplog.text  # the failure is named, not swallowed


@pytest.mark.slow
def test_inductor_compiled_training_step_matches_eager():
    from equipose.platform.module import compile_in_place

    torch.manual_seed(0)
    eager, compiled = _module().eval(), _module().eval()  # eval: no random mapper points, fixed batch norm
    compiled.load_state_dict(eager.state_dict())
    compile_in_place(compiled.model)
    x, rot = torch.randn(4, 1, 32, 32), so3.random_rotations(4, generator=torch.Generator().manual_seed(1))
    out = {}
    for name, m in (("eager", eager), ("compiled", compiled)):
        out[name] = m(x)
        m.loss(out[name], rot).loss.backward()
    torch.testing.assert_close(out["compiled"], out["eager"], atol=1e-4, rtol=1e-3)
    for (name, a), (_, b) in zip(eager.named_parameters(), compiled.named_parameters()):
        torch.testing.assert_close(b.grad, a.grad, atol=1e-4, rtol=1e-3, msg=name)


def test_channels_last_is_a_layout_not_a_change_of_numbers():
    torch.manual_seed(0)
    plain = _module()
    nhwc = PoseModule(model=dict(MODEL), loss={"name": "mse"}, class_names=("a",), channels_last=True)
    nhwc.load_state_dict(plain.state_dict())
    conv = next(m for m in nhwc.model.backbone.modules() if isinstance(m, torch.nn.Conv2d) and m.kernel_size != (1, 1))
    assert conv.weight.is_contiguous(memory_format=torch.channels_last) and not conv.weight.is_contiguous()
    x = torch.randn(2, 1, 32, 32)
    plain.eval(), nhwc.eval()
    torch.testing.assert_close(nhwc(x), plain(x), atol=1e-5, rtol=1e-4)


def test_a_weight_schedule_follows_the_trainers_steps():
    """loss.weights_from: before each training step the loss is told global step / total steps
    (the trainer's), so the weights reach loss.weights after the ramp's fraction of the steps."""
    import lightning as L
    from torch.utils.data import DataLoader

    from equipose.nn.losses import scheduled_weights

    g = torch.Generator().manual_seed(0)
    rot = so3.random_rotations(8, generator=g)
    items = [{"img": torch.rand(3, 32, 32, generator=g), "rot": rot[i], "cls": torch.tensor(0)} for i in range(8)]
    module = PoseModule(model=dict(MODEL, lmax=2), loss={"name": "mse", "weights_from": "paper", "weights_ramp": 0.5},
                        class_names=("a",), readout={"method": "hierarchical", "level": 2})
    seen = []

    class Record(L.Callback):
        def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx):
            seen.append((pl_module.loss.progress, pl_module.loss.current_weights.clone()))

    trainer = L.Trainer(accelerator="cpu", max_epochs=2, logger=False, enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, limit_val_batches=0, callbacks=[Record()])
    trainer.fit(module, DataLoader(items, batch_size=2))  # 4 steps an epoch, 8 in all
    assert [p for p, _ in seen] == [step / 8 for step in range(8)]
    loss = module.loss
    for progress, weights in seen:
        assert torch.equal(weights, scheduled_weights(loss.start_weights, loss.weights, progress, 0.5))
    assert not torch.equal(seen[0][1], loss.weights) and torch.equal(seen[-1][1], loss.weights)
