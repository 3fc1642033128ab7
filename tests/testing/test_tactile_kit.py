"""check_tactile_array: passes on good backends, and each check catches its broken fake."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pytest

from handsdk.interfaces import RawTactile
from handsdk.testing.fakes import FakeTactileArray
from handsdk.testing.tactile import ConformanceError, check_tactile_array


class _Broken(FakeTactileArray):
    backend: ClassVar[str] = "broken"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._t = 0.0

    def counts(self) -> np.ndarray:
        return np.tile(self.layout.rest_counts, (self.layout.n_taxels, 1))

    def _read(self) -> RawTactile:
        self._t += 0.001
        return RawTactile(self._t, self.counts())


class ReadsWhileClosed(_Broken):
    def _require_connected(self) -> None:
        pass


class NonFinite(_Broken):
    def counts(self) -> np.ndarray:
        out = super().counts()
        out[3, 1] = np.nan
        return out


class OutOfRange(_Broken):
    def counts(self) -> np.ndarray:
        return super().counts() + 70000.0


class GoesBackInTime(_Broken):
    def _read(self) -> RawTactile:
        self._t -= 0.001
        return RawTactile(self._t, self.counts())


class Frozen(_Broken):
    def _read(self) -> RawTactile:
        return RawTactile(1.0, self.counts())


class NoisyAfterTare(_Broken):
    def tare(self, n_samples: int = 20) -> np.ndarray:
        baseline = super().tare(n_samples)
        self.calibration.baseline = baseline - 5000.0  # a tare that leaves 1 N (z) everywhere
        return baseline


class CloseTwiceFails(_Broken):
    def _close(self) -> None:
        if getattr(self, "_closed_once", False):
            raise RuntimeError("already closed")
        self._closed_once = True

    def close(self) -> None:
        self._state = type(self._state).CONNECTED if getattr(self, "_closed_once", False) else self._state
        super().close()


@pytest.mark.parametrize("cls, check", [
    (ReadsWhileClosed, "check_read_before_connect_raises"),
    (NonFinite, "check_frame_shape_and_values"),
    (OutOfRange, "check_frame_shape_and_values"),
    (GoesBackInTime, "check_timestamps_do_not_go_back"),
    (Frozen, "check_new_frames_arrive"),
    (NoisyAfterTare, "check_tare_zeroes_an_unloaded_array"),
    (CloseTwiceFails, "check_close_twice_and_context_manager"),
])
def test_each_check_catches_its_fake(cls, check):
    with pytest.raises(ConformanceError, match=check):
        check_tactile_array(cls)


def test_message_names_the_device_and_what_broke():
    with pytest.raises(ConformanceError, match=r"tactile 'index' \(broken\) gave non-finite counts"):
        check_tactile_array(NonFinite)


def test_good_fakes_pass_on_every_layout():
    for layout in ("seed_fingertip_24", "xela_uscuah_30", "xela_uspa44_16", "xela_uspa46_24"):
        assert len(check_tactile_array(lambda layout=layout: FakeTactileArray(layout=layout))) == 9


def test_sim_backend_passes():
    world_module = pytest.importorskip("handsdk.sim.world")
    from handsdk.sim.backends import MujocoTactileArray
    from handsdk.sim.config import SimConfig

    world = world_module.World(SimConfig())
    check_tactile_array(lambda: MujocoTactileArray("index", world, "index"), advance=world.step_control)
