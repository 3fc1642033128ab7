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


def test_back_to_back_commands_move_the_target_at_the_rate_limit_not_a_step_each():
    # issue 38 item 12: twenty commands in 0.68 ms moved a target 1.0 rad under a per-call step
    guard = TargetGuard(allegro_spec(max_step=1.0))
    spec = guard.spec
    start = (spec.lower + spec.upper) / 2
    sent, now = start, 0.0
    guard.reset()
    sent = guard.apply(JointTarget(start), start, now).positions
    for _ in range(20):
        now += 0.68e-3 / 20
        sent = guard.apply(JointTarget(start + 1.0), sent, now).positions
    moved = np.max(np.abs(sent - start))
    assert moved == pytest.approx(guard.max_speed * 0.68e-3, rel=1e-3)


def test_the_rate_is_max_speed_and_a_pause_allows_one_max_step_only():
    guard = TargetGuard(SPEC)
    assert guard.max_speed == pytest.approx(5.0)  # allegro_spec: 0.05 rad per 10 ms
    ref = (SPEC.lower + SPEC.upper) / 2
    first = guard.apply(JointTarget(ref + 1.0), ref, now=10.0).positions
    assert np.max(first - ref) == pytest.approx(SPEC.max_step)  # first after reset: one step
    after_pause = guard.apply(JointTarget(ref + 1.0), first, now=70.0).positions
    assert np.max(after_pause - first) == pytest.approx(SPEC.max_step)  # a minute later: still one step
    soon = guard.apply(JointTarget(ref + 1.0), after_pause, now=70.002).positions
    assert np.max(soon - after_pause) == pytest.approx(0.01)  # 5 rad/s x 2 ms


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 0.05), min_size=1, max_size=30), st.floats(-3.0, 3.0))
def test_no_sequence_of_commands_outruns_max_speed(gaps, goal):
    guard = TargetGuard(SPEC)
    ref = (SPEC.lower + SPEC.upper) / 2
    sent = guard.apply(JointTarget(ref + goal), ref, now=0.0).positions
    first, now = sent, 0.0
    for gap in gaps:
        now += gap
        sent = guard.apply(JointTarget(ref + goal), sent, now).positions
    # time is taken to the microsecond, so each command may gain half a microsecond
    assert np.all(np.abs(sent - first) <= guard.max_speed * (now + 0.5e-6 * len(gaps)) + 1e-12)


def test_a_spec_with_its_own_max_speed_uses_it():
    from dataclasses import replace

    guard = TargetGuard(replace(SPEC, max_speed=1.0))
    ref = (SPEC.lower + SPEC.upper) / 2
    sent = guard.apply(JointTarget(ref + 1.0), ref, now=0.0).positions
    later = guard.apply(JointTarget(ref + 1.0), sent, now=0.01).positions
    assert np.max(later - sent) == pytest.approx(0.01)


def test_a_hand_rate_limits_commands_on_its_own_clock():
    from handsdk.testing.fakes import FakeHand

    class Clock:
        t = 0.0

        def now(self) -> float:
            return self.t

    clock = Clock()
    with FakeHand(clock=clock) as hand:
        hand.activate()
        start = np.array(hand.read().positions)
        goal = np.clip(start + 1.0, hand.spec.lower, hand.spec.upper)
        hand.command(JointTarget(goal))
        first = hand.command(JointTarget(goal)).positions  # no time passed: no further move
        clock.t += 0.004
        later = hand.command(JointTarget(goal)).positions
    assert np.max(np.abs(first - start)) <= hand.spec.max_step + 1e-12
    assert np.max(np.abs(later - first)) == pytest.approx(0.02)  # 5 rad/s x 4 ms
