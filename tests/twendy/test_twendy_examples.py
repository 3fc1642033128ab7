"""The TWENDY-ONE examples run as a user would run them."""

import subprocess
import sys
from pathlib import Path

import h5py

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_glove_teleoperation_gathers_varied_demonstrations_as_episodes(tmp_path):
    result = subprocess.run([sys.executable, str(EXAMPLES / "twendy_glove_teleop.py"), "2", str(tmp_path)],
                            capture_output=True, text=True, timeout=300, check=True)
    lines = result.stdout.splitlines()
    assert lines[-1].startswith("2 of 2 demonstrations succeeded")
    episodes = sorted(tmp_path.glob("*.h5"))
    assert len(episodes) == 2
    with h5py.File(episodes[0], "r") as a, h5py.File(episodes[1], "r") as b:
        assert a["steps/action"].shape[1] == 13
        assert a["streams/hand/spring_displacements"].shape[1] == 6
        assert a["steps/action"].shape != b["steps/action"].shape or \
            (a["steps/action"][-1] != b["steps/action"][-1]).any()  # no two human trials alike


def test_the_bridge_example_moves_the_motor_and_reports_springs_and_joints():
    result = subprocess.run([sys.executable, str(EXAMPLES / "twendy_bridge_loop.py"), "1.5"],
                            capture_output=True, text=True, timeout=120, check=True)
    lines = result.stdout.splitlines()
    motors = [float(line.split()[4]) for line in lines if line.startswith("t ")]
    assert len(motors) == 3 and max(motors) - min(motors) > 0.1
    assert lines[-1].endswith("0 bad")
