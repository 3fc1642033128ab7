"""Software in the loop: the CAN driver, unchanged, against the emulator backed by the MuJoCo world.

The seeds' interpolation twist gives the same outcome as on the direct MuJoCo hand (issue 3 item
5), and the Hand conformance kit passes against driver + emulator.
"""

from __future__ import annotations

import pytest
from allegro_can_helpers import fresh_channel

from handsdk.config import seed_rig_config
from handsdk.drivers.allegro_can import AllegroCanHand
from handsdk.rig import Rig
from handsdk.sim.emulators.allegro_can import software_in_the_loop
from handsdk.sim.tasks import run_episode
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures
from handsdk.testing.hand import check_hand


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.0, 0.01, 0.0)])
def test_interpolation_twist_same_outcome_as_direct_mujoco(offset: tuple[float, float, float]) -> None:
    postures = load_postures("sphere_40")
    with Rig.from_config(seed_rig_config()) as rig:
        direct = run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, "twist", offset=offset)
    with software_in_the_loop(seed_rig_config(), channel=fresh_channel()) as sil:
        rig = sil.rig.activate()
        assert isinstance(rig.hand, AllegroCanHand)
        over_can = run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, "twist", offset=offset)
        assert rig.hand.fault is None and rig.hand.diagnostics.protocol_errors == 0
    assert (over_can.success, over_can.dropped, over_can.reason) == (direct.success, direct.dropped, direct.reason)
    assert over_can.posture_error == pytest.approx(direct.posture_error, abs=0.005)
    for a, b in zip(over_can.contact_errors, direct.contact_errors):
        assert a == b or abs(a - b) < 0.001  # within 1 mm on each pad (inf when dropped)


def test_conformance_kit_passes_on_driver_and_emulator() -> None:
    with software_in_the_loop(seed_rig_config(), channel=fresh_channel()) as sil:
        report = check_hand(sil.rig.hand, advance=sil.rig.tick)
    assert report.passed, str(report)
