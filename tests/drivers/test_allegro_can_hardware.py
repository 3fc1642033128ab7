"""The conformance kit against a real Allegro hand: opt-in only.

    HANDSDK_HARDWARE=1 HANDSDK_ALLEGRO_CHANNEL=can0 [HANDSDK_ALLEGRO_INTERFACE=socketcan] \
    [HANDSDK_ALLEGRO_ALLOW_MOTION=1] pytest tests/drivers/test_allegro_can_hardware.py -m hardware
"""

from __future__ import annotations

import os

import pytest

from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
from handsdk.hands import allegro
from handsdk.testing.hand import check_hand

pytestmark = pytest.mark.hardware

CHANNEL = os.environ.get("HANDSDK_ALLEGRO_CHANNEL")


@pytest.mark.skipif(os.environ.get("HANDSDK_HARDWARE") != "1" or not CHANNEL,
                    reason="needs HANDSDK_HARDWARE=1 and HANDSDK_ALLEGRO_CHANNEL")
def test_real_hand_passes_the_kit() -> None:
    cfg = AllegroCanConfig(interface=os.environ.get("HANDSDK_ALLEGRO_INTERFACE", "socketcan"),
                           channel=CHANNEL or "", side=os.environ.get("HANDSDK_ALLEGRO_SIDE", "right"),  # type: ignore[arg-type]
                           torque_scale=0.3)
    hand = AllegroCanHand("hand", cfg)

    def advance() -> None:
        for _ in range(3):
            hand.wait_cycle(timeout=0.1)

    report = check_hand(hand, advance=advance, joints=allegro.INDEX + allegro.THUMB,
                        allow_motion=os.environ.get("HANDSDK_ALLEGRO_ALLOW_MOTION") == "1")
    assert report.passed, str(report)
