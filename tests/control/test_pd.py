"""The PD law and the velocity estimate the Allegro driver's loop runs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.control.pd import PDLaw, VelocityEstimator

finite = st.floats(-10, 10)


@given(st.lists(st.tuples(finite, finite, finite, st.floats(0, 2)), min_size=1, max_size=16))
def test_torque_never_exceeds_the_limit(rows: list[tuple[float, float, float, float]]) -> None:
    target, q, qdot, limit = (np.array(c) for c in zip(*rows))
    law = PDLaw(np.full(len(rows), 3.0), np.full(len(rows), 0.1), limit)
    out = law.torque(target, q, qdot)
    assert np.all(np.abs(out) <= limit + 1e-12)


def test_pd_terms_and_feedforward() -> None:
    law = PDLaw(np.array([2.0]), np.array([0.5]), np.array([10.0]))
    assert law.torque(np.array([1.0]), np.array([0.0]), np.array([0.0])).tolist() == [2.0]
    assert law.torque(np.array([0.0]), np.array([0.0]), np.array([2.0])).tolist() == [-1.0]
    assert law.torque(np.zeros(1), np.zeros(1), np.zeros(1), np.array([0.3])).tolist() == [0.3]


def test_shapes_checked() -> None:
    with pytest.raises(ValueError, match="shapes"):
        PDLaw(np.zeros(2), np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match=">= 0"):
        PDLaw(np.zeros(1), np.zeros(1), np.array([-1.0]))


def test_velocity_converges_to_a_ramp_slope() -> None:
    est = VelocityEstimator(2, cutoff_hz=30.0, nominal_period=0.003)
    slope = np.array([1.5, -0.5])
    for k in range(200):
        v = est.update(slope * k * 0.003, k * 0.003)
    np.testing.assert_allclose(v, slope, rtol=1e-6)


def test_duplicate_or_late_samples_cannot_spike() -> None:
    est = VelocityEstimator(1, cutoff_hz=1e9, nominal_period=0.003)  # no filtering: raw difference
    est.update(np.zeros(1), 0.0)
    v = est.update(np.full(1, 0.003), 0.0)  # same timestamp (duplicate): dt floored at period/4
    assert v[0] == pytest.approx(0.003 / 0.00075)
    est.reset()
    assert est.update(np.ones(1), 1.0)[0] == 0.0  # after reset the first sample reads as rest
