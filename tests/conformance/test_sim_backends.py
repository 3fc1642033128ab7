"""The conformance kit against every MuJoCo backend (drivers run it against their emulators)."""

import pytest

from handsdk.config import seed_rig_config
from handsdk.rig import Rig
from handsdk.testing import check_force_torque, check_hand, check_stage, check_tactile_array


@pytest.fixture
def rig():
    rig = Rig.from_config(seed_rig_config())
    yield rig
    rig.close()


def test_hand_kit_passes_on_mujoco(rig):
    rig.connect()
    report = check_hand(rig.hand, advance=rig.tick)
    assert report.passed, str(report)


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_force_torque_kit_passes_on_mujoco(rig, name):
    check_force_torque(lambda: rig.force_torque[name], advance=rig.tick)


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_tactile_kit_passes_on_mujoco(rig, name):
    check_tactile_array(lambda: rig.tactile[name], advance=rig.tick)


def test_stage_kit_passes_on_mujoco(rig):
    check_stage(lambda: rig.stage, advance=rig.tick)
