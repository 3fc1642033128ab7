"""Every kit refuses a backend whose returned samples change afterwards (issue: a backend that
handed out its cached object, and the age stamped into it on the next read)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from handsdk.interfaces import HandState, Wrench
from handsdk.interfaces.samples import stamped
from handsdk.testing.fakes import FakeForceTorque, FakeHand
from handsdk.testing.force_torque import ConformanceError, check_returned_wrenches_never_change
from handsdk.testing.hand import check_hand
from handsdk.testing.immutability import sample_mutation


def test_stamped_returns_a_copy_and_leaves_the_original() -> None:
    cached = Wrench(1.0, "index", np.zeros(3), np.zeros(3))
    first = stamped(cached, 1.5)
    second = stamped(cached, 2.0)
    assert first is not cached and first.age == 0.5 and second.age == 1.0 and cached.age == 0.0
    assert first.force is cached.force  # the read-only arrays are shared, not copied


class CachedWrench(FakeForceTorque):
    """Serves one cached sample and stamps its age in place: what the kit must catch."""

    cached = Wrench(0.0, "index", np.zeros(3), np.zeros(3))

    def read(self) -> Wrench:
        self._require_connected()
        object.__setattr__(self.cached, "age", self.clock.now())
        return self.cached


class WriteableForce(FakeForceTorque):
    def read(self) -> Wrench:
        w = super().read()
        force = np.zeros(3)
        object.__setattr__(w, "force", force)
        return w


@pytest.mark.parametrize(("cls", "message"), [(CachedWrench, "same object"), (WriteableForce, "writeable")])
def test_force_torque_kit_refuses_mutable_samples(cls: type[FakeForceTorque], message: str) -> None:
    with pytest.raises(ConformanceError, match=message):
        check_returned_wrenches_never_change(lambda: cls("index"), advance=lambda: None)


class AgeingHand(FakeHand):
    """Returns fresh objects, but changes the one it returned last on every read."""

    last: HandState | None = None

    def read(self) -> HandState:
        if self.last is not None:
            object.__setattr__(self.last, "age", self.last.age + 1.0)
        self.last = super().read()
        return self.last


def test_hand_kit_names_a_sample_that_changes_later() -> None:
    report = check_hand(AgeingHand(), advance=lambda: None)
    failed = {r.name: r.message for r in report.failures}
    assert "['age']" in failed["returned_states_never_change"]


def test_a_good_backend_passes_and_a_non_dataclass_is_named() -> None:
    hand = FakeHand()
    hand.connect()
    assert sample_mutation(hand.read, lambda: None) is None
    assert "not a frozen dataclass" in (sample_mutation(lambda: {"age": 0}, lambda: None) or "")
    assert dataclasses.is_dataclass(hand.read())
