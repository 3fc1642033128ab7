"""The shared lifecycle and the Hand base's guarantees, on the in-memory fakes."""

import numpy as np
import pytest

from handsdk.interfaces import (
    JointTarget,
    NotActiveError,
    NotConnectedError,
    SafetyLimitError,
    State,
)
from handsdk.testing.fakes import FakeHand, FakeStage, FakeTactileArray


def test_read_before_connect_names_the_fix():
    hand = FakeHand()
    with pytest.raises(NotConnectedError, match="connect"):
        hand.read()


def test_command_before_activate_is_refused():
    with FakeHand() as hand:
        with pytest.raises(NotActiveError, match="activate"):
            hand.command(JointTarget(hand.read().positions))


def test_states_follow_the_lifecycle_and_close_is_idempotent():
    hand = FakeHand()
    assert hand.state is State.CLOSED
    hand.connect()
    assert hand.state is State.CONNECTED
    hand.activate()
    assert hand.state is State.ACTIVE
    hand.close()
    hand.close()
    assert hand.state is State.CLOSED


def test_context_manager_closes_on_exception():
    hand = FakeHand()
    with pytest.raises(RuntimeError):
        with hand:
            hand.activate()
            raise RuntimeError("boom")
    assert hand.state is State.CLOSED


@pytest.mark.parametrize("bad", [np.full(16, np.nan), np.full(16, np.inf), np.zeros(15), np.zeros((2, 8))])
def test_bad_targets_are_refused_and_nothing_is_sent(bad):
    with FakeHand() as hand:
        hand.activate()
        before = hand.read().positions.copy()
        with pytest.raises(SafetyLimitError, match="nothing was sent"):
            hand.command(JointTarget(bad))
        np.testing.assert_array_equal(hand.read().positions, before)
        assert hand.last_sent is None


def test_command_returns_what_was_sent_after_clamping():
    with FakeHand() as hand:
        hand.activate()
        sent = hand.command(JointTarget(np.full(16, 10.0)))
        start = hand.read().positions
        assert np.all(sent.positions <= hand.spec.upper)
        np.testing.assert_array_equal(start, sent.positions)


def test_samples_carry_their_age():
    t = [10.0]

    class Clock:
        def now(self):
            return t[0]

    with FakeTactileArray(clock=Clock()) as array:
        frame = array.read()
        assert frame.age == 0.0
        assert frame.counts.shape == (24, 3)
        assert not frame.counts.flags.writeable


def test_stage_soft_limits_refuse_before_moving():
    with FakeStage() as stage:
        stage.activate()
        with pytest.raises(SafetyLimitError, match="soft limits"):
            stage.move_to([0.0, 0.0, 1.0])
        with pytest.raises(SafetyLimitError):
            stage.move_to([np.nan, 0.0, 0.0])
        assert stage.move_to([0.00123, 0, 0])[0] == pytest.approx(0.0012)
