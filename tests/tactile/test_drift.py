import numpy as np
import pytest

from handsdk.interfaces.tactile import TactileCalibration
from handsdk.layouts import load_layout
from handsdk.tactile.drift import DriftTracker


def test_follows_slow_drift_and_keeps_contact():
    tracker = DriftTracker(np.zeros((2, 3)), time_constant=1.0, contact_threshold=100.0)
    for step in range(1000):  # 10 s of 0.01 s readings, drifting 5 counts/s; taxel 1 pressed in z
        reading = np.full((2, 3), 5.0 * step * 0.01)
        reading[1, 2] += 3000.0
        tracker.update(reading, dt=0.01)
    assert tracker.baseline[0] == pytest.approx([50.0] * 3, abs=6.0)  # lags drift by ~rate * tau
    assert tracker.baseline[1, 2] == 0.0


def test_applies_to_a_calibration():
    layout = load_layout("seed_fingertip_24")
    calibration = TactileCalibration.nominal(layout)
    tracker = DriftTracker.from_calibration(calibration, time_constant=0.5)
    tracker.update(calibration.baseline + 10.0, dt=10.0)
    tracker.apply_to(calibration)
    assert np.allclose(calibration.to_newtons(calibration.baseline + 0.0), 0.0)
    assert np.allclose(calibration.baseline, TactileCalibration.nominal(layout).baseline + 10.0, atol=1e-6)


def test_refuses_bad_arguments():
    with pytest.raises(ValueError):
        DriftTracker(np.zeros((1, 3)), time_constant=0.0)
    with pytest.raises(ValueError, match="do not match"):
        DriftTracker(np.zeros((1, 3))).update(np.zeros((2, 3)), dt=0.1)
