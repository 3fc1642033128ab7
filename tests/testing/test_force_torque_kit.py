"""The ForceTorque kit passes a good sensor and names the broken promise of each broken one."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from handsdk.interfaces import Wrench
from handsdk.testing.fakes import FakeForceTorque
from handsdk.testing.force_torque import ConformanceError, check_force_torque


class _Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        self.t += 0.001
        return self.t


class NaNForce(FakeForceTorque):
    def _read(self) -> Wrench:
        return Wrench(self.clock.now(), self.name, np.array([np.nan, 0, 0]), np.zeros(3))


class BackInTime(FakeForceTorque):
    t = 10.0

    def _read(self) -> Wrench:
        self.t -= 0.01
        return Wrench(self.t, self.name, np.zeros(3), np.zeros(3))


class WrongSource(FakeForceTorque):
    def _read(self) -> Wrench:
        return Wrench(self.clock.now(), "elsewhere", np.zeros(3), np.zeros(3))


class ReadsWhenClosed(FakeForceTorque):
    def read(self) -> Wrench:
        return self._read()


class IgnoresBias(FakeForceTorque):
    def _read(self) -> Wrench:
        return Wrench(5.0, self.name, np.ones(3), np.ones(3))

    def read(self) -> Wrench:
        self._require_connected()
        return self._read()


class WrongShape(FakeForceTorque):
    def _read(self) -> Wrench:
        return Wrench(self.clock.now(), self.name, np.zeros(2), np.zeros(3))


class CloseFailsTwice(FakeForceTorque):
    closes = 0

    def close(self) -> None:
        self.closes += 1
        if self.closes > 1:
            raise RuntimeError("already closed")
        super().close()


def test_a_good_sensor_passes() -> None:
    assert len(check_force_torque(lambda: FakeForceTorque("index", clock=_Clock()))) == 7


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (NaNForce, r"check_wrench_is_finite_3_plus_3: .* non-finite force"),
        (BackInTime, r"check_timestamps_do_not_go_back: .* went back in time"),
        (WrongSource, r"check_source_is_the_device: .* 'elsewhere'"),
        (ReadsWhenClosed, r"check_read_before_connect_raises: .* before connect"),
        (IgnoresBias, r"check_tare_removes_the_bias: .* after tare"),
        (WrongShape, r"check_wrench_is_finite_3_plus_3: .* ProtocolError"),
        (CloseFailsTwice, r"check_close_twice_and_context_manager: .* second close"),
    ],
)
def test_each_broken_sensor_fails_its_check(cls: Callable[..., FakeForceTorque], message: str) -> None:
    with pytest.raises(ConformanceError, match=message):
        check_force_torque(lambda: cls("index", clock=_Clock()))
