"""``handsdk devices`` lists Digits from sysfs; ``handsdk emulate digit`` serves a stream."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest

from handsdk.cli import main
from handsdk.drivers.digit import DigitCamera, DigitConfig


def test_devices_lists_a_digit_by_serial_and_firmware(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from test_digit_driver import _sysfs

    assert main(["devices", "--no-probe", "--sysfs", str(_sysfs(tmp_path))]) == 0
    assert "/dev/video2  [DIGIT serial D20396, firmware 2.00]" in capsys.readouterr().out
    assert main(["devices", "--no-probe", "--sysfs", str(tmp_path / "none")]) == 0
    assert "DIGIT" not in capsys.readouterr().out


def test_emulate_digit_serves_what_the_driver_reads(capsys: pytest.CaptureFixture[str]) -> None:
    done: list[int] = []
    runner = threading.Thread(target=lambda: done.append(main(
        ["emulate", "digit", "--source", "synthetic", "--frames", "10", "--port", "0", "--duration-s", "10"])))
    runner.start()
    url = ""
    deadline = time.monotonic() + 20
    while not url and time.monotonic() < deadline:
        out = capsys.readouterr().out
        url = next((w.rstrip(";") for w in out.split() if w.startswith("http://")), "")
        time.sleep(0.1)
    assert url
    with DigitCamera("thumb", DigitConfig(source=url)) as camera:
        assert camera.wait_for_frame().image.shape == (320, 240, 3)
    runner.join()
    assert done == [0]


def test_check_runs_the_camera_kit_on_a_digit_stream(capsys: pytest.CaptureFixture[str]) -> None:
    from handsdk.sim.emulators.digit_stream import DigitStreamEmulator, synthetic_frames

    with DigitStreamEmulator(synthetic_frames(10)) as server:
        assert main(["check", "digit", f"source={server.url}"]) == 0
    out = capsys.readouterr().out
    assert "ok  check_rate_matches_the_stream_mode" in out and "FAILED" not in out
