"""Zaber ASCII and GRBL tables: golden lines from the public docs, round trips, fuzzing."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.drivers.xyz_stage import grbl, zaber
from handsdk.interfaces import DeviceFaultError, ProtocolError


# -- Zaber -----------------------------------------------------------------------------------
def test_zaber_checksum_example_from_zproto():
    assert zaber.checksum("01 tools echo") == 0x8F


def test_zaber_reply_examples_from_the_docs():
    reply = zaber.parse_reply("@01 0 OK IDLE -- 0")
    assert (reply.kind, reply.device, reply.axis, reply.is_ok, reply.is_busy, reply.warning) == (
        "reply", 1, 0, True, False, "--")
    rejected = zaber.parse_reply("@01 1 12 RJ IDLE -- BADCOMMAND")
    assert rejected.message_id == 12 and not rejected.is_ok and rejected.data == "BADCOMMAND"
    with pytest.raises(zaber.ZaberRejectedError, match="BADCOMMAND") as info:
        rejected.raise_for_fault("stage")
    assert info.value.reason == "BADCOMMAND"
    assert zaber.parse_reply("!01 1 IDLE --").kind == "alert"
    assert zaber.parse_reply("#01 0 some text").data == "some text"


def test_zaber_fault_flag_is_a_device_fault():
    with pytest.raises(DeviceFaultError, match="FS .stalled and stopped"):
        zaber.parse_reply("@02 1 OK IDLE FS 0").raise_for_fault("stage")


def test_zaber_checksum_checked_on_replies():
    line = zaber.ZaberReply("reply", 1, 1, 5, data="123").encode(with_checksum=True).decode()
    assert zaber.parse_reply(line).value == 123
    with pytest.raises(ProtocolError, match="checksum"):
        zaber.parse_reply(line.replace("123", "124"))


def test_zaber_command_round_trip():
    command = zaber.ZaberCommand(1, 2, "move abs 1000", 7)
    assert command.encode() == b"/1 2 7 move abs 1000\n"
    assert zaber.ZaberCommand.parse(command.encode(with_checksum=True).decode()) == command
    assert zaber.ZaberCommand.parse("/") == zaber.ZaberCommand(0, 0, "")


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80))
def test_zaber_parser_any_text_parses_or_raises_protocol_error(text):
    try:
        zaber.parse_reply(text)
    except ProtocolError:
        pass


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 99), st.integers(0, 9), st.integers(0, 99), st.booleans(), st.booleans(),
       st.sampled_from(sorted(zaber.WARNING_FLAGS) + ["--"]), st.integers(-10**9, 10**9), st.booleans())
def test_zaber_reply_round_trip(device, axis, ident, ok, busy, warning, value, checksum):
    reply = zaber.ZaberReply("reply", device, axis, ident, ok, busy, warning, str(value))
    assert zaber.parse_reply(reply.encode(checksum).decode()) == reply


# -- GRBL ------------------------------------------------------------------------------------
def test_grbl_status_examples_from_interface_md():
    status = grbl.parse_status("<Idle|MPos:0.000,-10.000,5.000|FS:0,0|WCO:0.000,1.551,5.664>")
    assert status.is_idle and status.machine_position.tolist() == [0.0, -10.0, 5.0]
    wpos = grbl.parse_status("<Run|WPos:1.000,1.000,1.000|WCO:1.000,2.000,3.000>")
    assert wpos.state == "Run" and wpos.machine_position.tolist() == [2.0, 3.0, 4.0]
    assert grbl.parse_status("<Hold:1|MPos:0,0,0>").substate == 1


def test_grbl_status_v09_form():
    status = grbl.parse_status("<Idle,MPos:1.000,2.000,3.000,WPos:0.000,0.000,0.000>")
    assert status.machine_position.tolist() == [1.0, 2.0, 3.0]


def test_grbl_errors_and_alarms_are_typed():
    error = grbl.error_for("error:9", "stage")
    assert isinstance(error, grbl.GrblError) and error.code == 9 and "alarm" in str(error)
    alarm = grbl.error_for("ALARM:2", "stage")
    assert isinstance(alarm, grbl.GrblAlarmError) and isinstance(alarm, DeviceFaultError)
    assert "soft limit" in str(alarm)
    assert grbl.error_for("ok", "stage") is None
    with pytest.raises(ProtocolError):
        grbl.error_for("error:x", "stage")


def test_grbl_tables_cover_the_documented_codes():
    assert set(range(1, 18)) | set(range(20, 39)) == set(grbl.ERROR_CODES)
    assert set(grbl.ALARM_CODES) == set(range(1, 10))


def test_grbl_banner():
    assert grbl.is_banner("Grbl 1.1h ['$' for help]")
    assert not grbl.is_banner("ok")


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80))
def test_grbl_status_parser_any_text(text):
    try:
        status = grbl.parse_status(text)
    except ProtocolError:
        return
    assert status.machine_position.shape == (3,) and np.all(np.isfinite(status.machine_position))


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(grbl.STATES), st.lists(st.floats(-1e4, 1e4), min_size=3, max_size=3))
def test_grbl_status_round_trip(state, position):
    status = grbl.parse_status(grbl.format_status(state, np.array(position)))
    assert status.state == state and np.allclose(status.machine_position, position, atol=6e-4)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=30))
def test_grbl_error_for_any_text(text):
    try:
        grbl.error_for(text, "stage")
    except ProtocolError:
        pass


# -- hostile input: every parser answers or raises ProtocolError, never anything else ---------
@settings(max_examples=300, deadline=None)
@given(st.text(max_size=80))
def test_zaber_command_parser_any_text(text):
    try:
        zaber.ZaberCommand.parse(text)
    except ProtocolError:
        pass


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(max_size=40), st.integers(-10**400, 10**400).map(str),
                 st.sampled_from(["²", "١٢", "-", "--5", "9" * 5000, "1e9", " 12"])))
def test_zaber_reply_value_is_a_bounded_int_or_a_protocol_error(data):
    reply = zaber.ZaberReply("reply", 1, 1, 1, data=data)
    try:
        value = reply.value
    except ProtocolError:
        return
    assert isinstance(value, int) and abs(value) < 10**19
    assert np.isfinite(value * 0.49609375e-6)


@settings(max_examples=200, deadline=None)
@given(st.one_of(st.text(max_size=40),
                 st.sampled_from(["error:²", "ALARM:٣", "error:" + "9" * 5000, "ALARM:-1", "error: 5"])))
def test_grbl_error_for_hostile_codes(text):
    try:
        error = grbl.error_for(text, "stage")
    except ProtocolError:
        return
    assert error is None or 0 <= error.code <= 999


class ScriptedLines:
    """A LinePort stand-in: lines the 'controller' sends, given up front; what the host writes."""

    def __init__(self, replies: list[str]) -> None:
        self.replies = list(replies)
        self.written: list[str] = []

    def write_line(self, text: str) -> None:
        self.written.append(text)

    def write_bytes(self, data: bytes) -> None:
        self.written.append(data.decode("latin-1"))

    def read_line(self, timeout: float) -> str | None:
        if timeout <= 0:
            return None  # a line arrives only while the host waits for one
        return self.replies.pop(0) if self.replies else None


_NOT_A_REPLY = st.text(max_size=30).filter(
    lambda t: t.strip() == t and t != "ok" and not t.startswith(("error:", "ALARM:", "[GC:", "Grbl "))
    and t != grbl.RESET_TO_CONTINUE)


@settings(max_examples=200, deadline=None)
@given(st.lists(_NOT_A_REPLY, max_size=8), st.booleans())
def test_grbl_line_succeeds_only_on_its_own_ok(noise, answered):
    """Whatever else Grbl sends, a line succeeds only when an ok comes for it, and otherwise
    times out (typed); noise never breaks the client."""
    from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
    from handsdk.drivers.xyz_stage.grbl_client import GrblClient
    from handsdk.interfaces import DeviceTimeoutError

    lines = ScriptedLines(noise + (["ok"] if answered else []))
    client = GrblClient(lines, XyzSerialStageConfig(protocol="grbl", port="x", reply_timeout=0.05,  # type: ignore[arg-type]
                                                     grbl_hold_timeout=0.05, grbl_boot_timeout=0.05), "stage")
    if answered:
        client.send_line("G21 G90")
    else:
        with pytest.raises(DeviceTimeoutError):
            client.send_line("G21 G90")
        lines.replies = ["[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]", "ok", "error:33"]
        with pytest.raises(grbl.GrblError):  # resynchronised first: error:33 answers this line
            client.send_line("G90 G1 X1")
        assert lines.written[-2:] == ["$G", "G90 G1 X1"]


def test_grbl_resync_without_parser_state_support_counts_answers():
    """A Grbl-like controller that refuses $G (error:3): the late ok, then $G's error, account for
    every line, so the next line is matched without a reset."""
    from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
    from handsdk.drivers.xyz_stage.grbl_client import GrblClient
    from handsdk.interfaces import DeviceTimeoutError

    lines = ScriptedLines([])
    client = GrblClient(lines, XyzSerialStageConfig(protocol="grbl", port="x", reply_timeout=0.05),  # type: ignore[arg-type]
                        "stage")
    with pytest.raises(DeviceTimeoutError):
        client.send_line("G90 G1 X1")
    lines.replies = ["ok", "error:3", "error:33"]  # the late ok, $G refused, this line's answer
    with pytest.raises(grbl.GrblError) as info:
        client.send_line("G90 G1 X2")
    assert info.value.code == 33 and lines.written[-2:] == ["$G", "G90 G1 X2"]


def test_grbl_positions_are_in_the_work_frame_the_moves_use():
    """WCO comes only now and then (interface.md): the last one is kept, so positions stay in the
    G90 frame the driver commands in."""
    from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
    from handsdk.drivers.xyz_stage.grbl_client import GrblClient

    assert grbl.parse_status("<Idle,MPos:5.000,2.000,3.000,WPos:1.000,2.000,3.000>").work_offset.tolist() == [
        4.0, 0.0, 0.0]
    lines = ScriptedLines(["<Idle|MPos:11.000,2.000,3.000|FS:0,0|WCO:10.000,0.000,0.000>",
                           "<Idle|MPos:12.000,2.000,3.000|FS:0,0>"])
    client = GrblClient(lines, XyzSerialStageConfig(protocol="grbl", port="x", reply_timeout=0.05),  # type: ignore[arg-type]
                        "stage")
    assert np.allclose(client.status()[0], [0.001, 0.002, 0.003])
    assert np.allclose(client.status()[0], [0.002, 0.002, 0.003])
