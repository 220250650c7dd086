import math

import pytest
import torch

from equipose import so3


def test_uniform_log_likelihood_is_minus_two_ln_pi():
    rot = so3.random_rotations(6)
    zero = torch.zeros(6, 455)
    for grid in (1, 3, so3.so3_grid("fibonacci", size=1000), so3.so3_grid("random", size=500).rotations):
        ll = so3.log_likelihood(zero, rot, grid)
        assert torch.allclose(ll, torch.full((6,), -2 * math.log(math.pi)), atol=1e-5)


def test_probabilities_and_streamed_logsumexp():
    psi = so3.flat_wigner(so3.random_rotations(3), 4) * 2
    logits = so3.grid_logits(psi, 2)
    assert logits.shape == (3, 4608)
    probs = so3.grid_probabilities(psi, 2)
    assert torch.allclose(probs.sum(1), torch.ones(3))
    assert torch.allclose(so3.grid_logsumexp(psi, 2, chunk_size=333), torch.logsumexp(logits, 1), rtol=1e-5)
    # the logits are the inner products with the grid's Wigner vectors
    ref = psi @ so3.flat_wigner(so3.so3_healpix_grid(2), 4).T
    assert torch.allclose(logits, ref, atol=1e-4)


def test_log_likelihood_definition_and_sets():
    rot = so3.random_rotations(4, dtype=torch.float64)
    psi = so3.flat_wigner(rot, 6) * 0.5
    level = 2
    logits = so3.grid_logits(psi, level)
    nearest = so3.so3_healpix_nearest(rot, level)
    expected = logits.gather(1, nearest[:, None])[:, 0] - torch.logsumexp(logits, 1) + math.log(4608 / math.pi**2)
    ll = so3.log_likelihood(psi, rot, level)
    assert torch.allclose(ll, expected, atol=1e-9)
    # a set of equivalent ground truths averages over the set
    other = so3.random_rotations(4, dtype=torch.float64)
    pair = torch.stack([rot, other], 1)
    ll_pair = so3.log_likelihood(psi, pair, level)
    assert torch.allclose(ll_pair, 0.5 * (ll + so3.log_likelihood(psi, other, level)), atol=1e-9)
    assert torch.allclose(so3.log_likelihood(psi, torch.stack([rot, rot], 1), level), ll, atol=1e-9)
    # a confident, correct prediction scores far above uniform, a wrong rotation below it
    assert (ll > 0).all() and (so3.log_likelihood(psi, other, level) < ll).all()


def test_bad_input():
    psi = torch.zeros(2, 455)
    with pytest.raises(ValueError, match="rotations"):
        so3.log_likelihood(psi, so3.random_rotations(3), 1)
    with pytest.raises(ValueError, match="rotations"):
        so3.log_likelihood(psi, torch.randn(2, 3, 3), 1)
    with pytest.raises(ValueError, match="grid"):
        so3.grid_logits(psi, 9)
    with pytest.raises(ValueError, match="grid"):
        so3.grid_logits(psi, torch.randn(5, 3, 3))


def test_padded_sets_average_over_their_valid_members():
    rot = so3.random_rotations(3, dtype=torch.float64)
    other = so3.random_rotations(3, dtype=torch.float64)
    psi = so3.flat_wigner(rot, 4) * 0.3
    padded = torch.stack([rot, other, rot], 1)  # row 0 counts 1 member, rows 1-2 count 2
    n = torch.tensor([1, 2, 2])
    ll = so3.log_likelihood(psi, padded, 2, n_equiv=n)
    expected = torch.stack([so3.log_likelihood(psi[i:i + 1], padded[i:i + 1, : int(n[i])], 2)[0] for i in range(3)])
    assert torch.allclose(ll, expected, atol=1e-10)
