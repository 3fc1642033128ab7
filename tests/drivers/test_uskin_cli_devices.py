"""``handsdk devices`` probes the uSkin, Zaber and GRBL emulators and names each."""

from __future__ import annotations

import pytest

from handsdk.cli import main
from handsdk.drivers.discovery import identify
from handsdk.sim.emulators._pty import PtyDevice
from handsdk.sim.emulators.uskin_serial import UskinBoardEmulator, rest_counts
from handsdk.sim.emulators.xyz_stage import GrblEmulator, ZaberEmulator


@pytest.fixture
def emulators():
    board = UskinBoardEmulator({0: rest_counts(), 1: rest_counts(16)}, board_id=2, rate_hz=500)
    zaber = ZaberEmulator()
    grbl = GrblEmulator()
    silent = PtyDevice("ttySILENT0")
    for emulator in (board, zaber, grbl):
        emulator.start()
    yield board, zaber, grbl, silent
    for emulator in (board, zaber, grbl, silent):
        emulator.close()


def test_identifies_each_device(emulators):
    board, zaber, grbl, silent = emulators
    assert identify(board.path, 0.3) == ("uSkin serial board: board 2 sensor 0 (24 taxels), "
                                         "board 2 sensor 1 (16 taxels)")
    assert identify(zaber.path, 0.3) == "Zaber ASCII: device 1, device 2, device 3"
    assert identify(grbl.path, 0.3).startswith("GRBL: Grbl 1.1h")
    assert identify(silent.path, 0.1).startswith("nothing recognised")
    assert identify("/nonexistent/tty", 0.1).startswith("cannot open")


def test_command_prints_one_line_per_port(emulators, capsys):
    board, zaber, _, _ = emulators
    assert main(["devices", "--no-list", "--timeout-s", "0.3", "--port", board.path, "--port", zaber.path]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 2 and "uSkin serial board" in out[0] and "Zaber ASCII" in out[1]


def test_no_probe_sends_nothing(emulators, capsys):
    _, zaber, _, _ = emulators
    main(["devices", "--no-list", "--no-probe", "--port", zaber.path])
    assert "->" not in capsys.readouterr().out and zaber.lines_received == 0


def test_check_and_emulate_commands(emulators, capsys):
    board, zaber, _, _ = emulators
    assert main(["check", "uskin", f"port={board.path}"]) == 0
    assert main(["check", "stage", "protocol=zaber", f"port={zaber.path}"]) == 2  # no --allow-motion
    assert main(["check", "stage.xyz_stage", "protocol=zaber", f"port={zaber.path}", "--allow-motion"]) == 0
    assert main(["check", "tactile.uskin_serial", f"port={board.path}", "sensor_id=1", "layout=xela_uspa44_16"]) == 0
    out = capsys.readouterr().out
    assert "ok  check_tare_zeroes_an_unloaded_array" in out and "ok  check_move_by_is_relative" in out
    assert main(["emulate", "zaber", "--duration-s", "0.05"]) == 0
    assert "emulating zaber at " in capsys.readouterr().out


def test_ports_are_listed_by_their_by_id_names(emulators, tmp_path, monkeypatch, capsys):
    from types import SimpleNamespace

    import serial.tools.list_ports

    from handsdk.drivers import discovery

    board = emulators[0]
    by_id = tmp_path / "by-id"
    by_id.mkdir()
    (by_id / "usb-LAB_uSkin_board_0001-if00-port0").symlink_to(board.path)
    monkeypatch.setattr(discovery, "BY_ID", str(by_id))
    monkeypatch.setattr(serial.tools.list_ports, "comports",
                        lambda: [SimpleNamespace(device=board.path, description="uSkin board")])
    assert main(["devices", "--timeout", "0.3"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(str(by_id / "usb-LAB_uSkin_board_0001-if00-port0"))
    assert "[uSkin board]" in line and "uSkin serial board: board 2 sensor 0" in line
