import numpy as np
import pytest

from handsdk.tactile.masks import dead_taxels_from_indices, find_dead_taxels


def _rest(n_taxels=6, seed=0):
    return np.random.default_rng(seed).normal([32768, 32768, 30000], 4.0, (40, n_taxels, 3))


def test_finds_stuck_pinned_and_far_taxels():
    samples = _rest()
    samples[:, 1] = 31000.0               # stuck: no noise
    samples[:, 3, 2] = 65535.0            # pinned at saturation on z
    samples[:, 4, 0] -= 20000.0           # rest far from the others (broken magnet)
    assert find_dead_taxels(samples).tolist() == [False, True, False, True, True, False]


def test_healthy_array_has_none():
    assert not find_dead_taxels(_rest()).any()


def test_from_indices():
    assert dead_taxels_from_indices([0, 5], 6).tolist() == [True, False, False, False, False, True]
    with pytest.raises(ValueError):
        dead_taxels_from_indices([6], 6)
    with pytest.raises(ValueError):
        find_dead_taxels(np.zeros((1, 4, 3)))
