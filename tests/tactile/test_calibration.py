import json

import numpy as np
import pytest

from handsdk.interfaces import ConfigurationError
from handsdk.interfaces.tactile import TactileCalibration
from handsdk.layouts import load_layout
from handsdk.tactile.calibration import fit_counts_per_newton, load_calibration, save_calibration


def test_fit_recovers_per_taxel_sensitivity():
    rng = np.random.default_rng(0)
    truth = rng.uniform(2000, 6000, (16, 3))
    baseline = np.full((16, 3), 30000.0)
    forces = rng.uniform(0, 2, (50, 16, 3))
    forces[:, 7, :] = 0.0  # never loaded
    counts = baseline + forces * truth + rng.normal(0, 2, forces.shape)
    gain = fit_counts_per_newton(counts, forces, baseline)
    assert np.all(np.isnan(gain[7]))
    live = np.arange(16) != 7
    assert np.allclose(gain[live], truth[live], rtol=0.01)


def test_file_round_trip_and_checks(tmp_path):
    layout = load_layout("xela_uspa44_16")
    calibration = TactileCalibration.nominal(layout)
    calibration.counts_per_newton[3] = [1000.0, 1100.0, 4200.0]
    calibration.dead[9] = True
    path = tmp_path / "cal.json"
    save_calibration(path, calibration, layout, rig="bench", reference="ATI Nano17")
    loaded = load_calibration(path, layout)
    assert np.array_equal(loaded.counts_per_newton, calibration.counts_per_newton)
    assert loaded.dead.tolist() == calibration.dead.tolist()
    assert json.loads(path.read_text())["provenance"]["reference"] == "ATI Nano17"
    with pytest.raises(ConfigurationError, match="made for layout"):
        load_calibration(path, load_layout("xela_uspa46_24"))
    data = json.loads(path.read_text())
    data["counts_per_newton"][0][0] = -1.0
    path.write_text(json.dumps(data))
    with pytest.raises(ConfigurationError, match="non-positive"):
        load_calibration(path, layout)
    with pytest.raises(ConfigurationError):
        load_calibration(tmp_path / "missing.json", layout)
