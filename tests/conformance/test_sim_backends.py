"""The conformance kit against every MuJoCo backend (drivers run it against their emulators)."""

import importlib

import pytest

from handsdk.config import seed_rig_config
from handsdk.rig import Rig


@pytest.fixture
def rig():
    rig = Rig.from_config(seed_rig_config())
    yield rig
    rig.close()


def kit(module: str, name: str):
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        pytest.skip(f"{module}.{name} not available")


def test_hand_kit_passes_on_mujoco(rig):
    check_hand = kit("handsdk.testing.hand", "check_hand")
    rig.connect()
    report = check_hand(rig.hand, advance=rig.tick)
    assert report.passed, str(report)


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_force_torque_kit_passes_on_mujoco(rig, name):
    check_force_torque = kit("handsdk.testing.force_torque", "check_force_torque")
    check_force_torque(lambda: rig.force_torque[name], advance=rig.tick)


@pytest.mark.parametrize("name", ["index", "thumb"])
def test_tactile_kit_passes_on_mujoco(rig, name):
    check_tactile_array = kit("handsdk.testing.tactile", "check_tactile_array")
    check_tactile_array(lambda: rig.tactile[name], advance=rig.tick)


def test_stage_kit_passes_on_mujoco(rig):
    check_stage = kit("handsdk.testing.stage", "check_stage")
    check_stage(lambda: rig.stage, advance=rig.tick)
