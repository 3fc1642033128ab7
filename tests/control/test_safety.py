import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from handsdk.control.safety import TargetGuard
from handsdk.hands.allegro import allegro_spec
from handsdk.interfaces import JointTarget, SafetyLimitError

SPEC = allegro_spec(max_step=0.05)
GUARD = TargetGuard(SPEC)
finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, 16, elements=finite), arrays(np.float64, 16, elements=finite))
def test_sent_targets_are_inside_limits_and_step(target, reference):
    sent = GUARD.apply(JointTarget(target), reference).positions
    assert np.all(sent >= SPEC.lower) and np.all(sent <= SPEC.upper)
    ref = np.clip(reference, SPEC.lower, SPEC.upper)
    assert np.all(np.abs(sent - ref) <= SPEC.max_step + 1e-12)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 15), st.sampled_from([np.nan, np.inf, -np.inf]))
def test_any_non_finite_value_is_refused_by_name(index, value):
    target = np.zeros(16)
    target[index] = value
    with pytest.raises(SafetyLimitError, match=SPEC.joint_names[index]):
        GUARD.apply(JointTarget(target), np.zeros(16))


def test_target_inside_the_step_passes_unchanged():
    ref = (SPEC.lower + SPEC.upper) / 2
    target = ref + 0.01
    np.testing.assert_allclose(GUARD.apply(JointTarget(target), ref).positions, target)
