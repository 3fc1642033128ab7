"""``handsdk check allegro`` and ``handsdk emulate allegro`` in-process, on the virtual bus."""

from __future__ import annotations

import pytest
from allegro_can_helpers import fresh_channel

from handsdk.cli import main
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, world_plant


@pytest.mark.parametrize("motion", [False, True])
def test_check_allegro_against_the_emulator(motion: bool, capsys: pytest.CaptureFixture[str]) -> None:
    channel = fresh_channel()
    with AllegroCanEmulator(channel=channel, plant=world_plant()).start():
        argv = ["check", "hand.allegro_can", "interface=virtual", f"channel={channel}"]
        assert main(argv + (["--allow-motion"] if motion else [])) == 0
    out = capsys.readouterr().out
    assert "checks passed" in out and "FAIL" not in out and "serial SAH040EMU00001" in out
    assert ("PASS  small_move" in out) == motion


def test_check_allegro_without_a_hand_fails_clearly(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", "allegro", "interface=virtual", f"channel={fresh_channel()}"]) == 1
    assert "no reply to HAND_INFO" in capsys.readouterr().out


def test_emulate_allegro_runs_for_a_duration(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["emulate", "allegro", "--interface", "virtual", "--channel", fresh_channel(),
            "--plant", "static", "--duration-s", "0.05", "--drop", "0.5"]
    assert main(argv) == 0
    assert "cycles" in capsys.readouterr().out
