"""The Hand conformance kit against a good fake, deliberately broken fakes, and the CAN driver."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from handsdk.hands import allegro
from handsdk.interfaces import HandState, JointTarget, State
from handsdk.interfaces.specs import frozen_array
from handsdk.testing.fakes import FakeHand
from handsdk.testing.hand import HandCheckError, check_hand


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def tick(self) -> None:
        self.t += 0.01


def run(hand_cls: type[FakeHand]):
    clock = FakeClock()
    return check_hand(hand_cls(clock=clock), advance=clock.tick)


class IgnoresCommands(FakeHand):
    def _send(self, target: JointTarget) -> JointTarget:
        return target  # reports it, never moves


class NanReader(FakeHand):
    def _read(self) -> HandState:
        q = np.array(self._q)
        q[0] = np.nan
        return HandState(self.clock.now(), self.name, q, np.zeros(16))


class MovesBeforeActivate(FakeHand):
    def command(self, target: JointTarget) -> JointTarget:
        if self.state is not State.ACTIVE:
            return target
        return super().command(target)


class NoClamp(FakeHand):
    def command(self, target: JointTarget) -> JointTarget:
        self._guard.check(target)
        self._last_sent = self._send(target)
        return self._last_sent


class AcceptsNan(FakeHand):
    def command(self, target: JointTarget) -> JointTarget:
        if not np.all(np.isfinite(target.positions)):
            return target
        return super().command(target)


class FrozenClock(FakeHand):
    def _read(self) -> HandState:
        return HandState(0.0, self.name, self._q, np.zeros(16))


class BadSpec(FakeHand):
    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)
        lower = np.array(allegro.LOWER)
        lower[3] = 5.0
        self._spec = dataclasses.replace(self._spec, lower=frozen_array(lower))


def test_good_fake_passes_and_state_is_restored() -> None:
    clock = FakeClock()
    hand = FakeHand(clock=clock)
    report = check_hand(hand, advance=clock.tick)
    assert report.passed, str(report)
    assert hand.state is State.CLOSED
    hand.connect().activate()
    assert check_hand(hand, advance=clock.tick).passed
    assert hand.state is State.ACTIVE
    hand.close()


@pytest.mark.parametrize(("fake", "check", "words"), [
    (IgnoresCommands, "small_move", "still more than half"),
    (NanReader, "read", "non-finite"),
    (MovesBeforeActivate, "command_before_activate", "did not raise NotActiveError"),
    (NoClamp, "clamps", "beyond the joint limits"),
    (AcceptsNan, "rejects_non_finite", "was accepted"),
    (FrozenClock, "fresh_samples", "did not advance"),
    (BadSpec, "spec", "lower is not below"),
])
def test_broken_fakes_fail_the_named_check(fake: type[FakeHand], check: str, words: str) -> None:
    report = run(fake)
    failed = {r.name: r.message for r in report.failures}
    assert check in failed, str(report)
    assert words in failed[check]
    with pytest.raises(HandCheckError, match=check):
        report.raise_if_failed()


def test_report_is_readable() -> None:
    text = str(run(IgnoresCommands))
    assert "FAIL  small_move" in text and "PASS  spec" in text and "checks passed" in text


def test_connect_failure_is_reported() -> None:
    class NoConnect(FakeHand):
        def _connect(self) -> None:
            raise OSError("no adapter")

    report = check_hand(NoConnect(), advance=lambda: None)
    assert not report.passed and "no adapter" in report.failures[0].message
