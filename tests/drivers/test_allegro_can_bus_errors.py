"""Opening a CAN bus fails with a hint for the interface and the cause (issue 37 item 8).

The causes are raised as python-can's interfaces raise them (messages and types copied from
python-can 4.x behaviour: a missing optional module, a missing vendor library, no SocketCAN, a
missing device), through a stand-in for ``can.Bus``; the unknown interface is python-can's own.
"""

from __future__ import annotations

import errno

import can
import pytest

from handsdk.drivers import _can
from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
from handsdk.interfaces import DeviceNotFoundError, HandsdkError


def _failing_bus(error: BaseException):
    def bus(**kwargs: object) -> can.BusABC:
        raise error

    return bus


def _message(monkeypatch: pytest.MonkeyPatch, interface: str, channel: str, error: BaseException) -> str:
    monkeypatch.setattr(_can.can, "Bus", _failing_bus(error))
    with pytest.raises(DeviceNotFoundError) as caught:
        _can.open_bus(interface, channel, 1_000_000, "hand")
    return str(caught.value)


def test_a_missing_optional_module_names_the_package_to_install(monkeypatch):
    error = can.CanInterfaceNotImplementedError(
        "Cannot import module can.interfaces.gs_usb for CAN interface 'gs_usb': No module named 'usb'")
    message = _message(monkeypatch, "gs_usb", "0", error)
    assert "`pip install pyusb`" in message and "ip link" not in message


def test_a_missing_serial_module_names_pyserial(monkeypatch):
    message = _message(monkeypatch, "slcan", "/dev/ttyACM0", ModuleNotFoundError("No module named 'serial'"))
    assert "`pip install pyserial`" in message and "ip link" not in message


@pytest.mark.parametrize(("interface", "error", "library"), [
    ("pcan", OSError("pcanbasic library not found."), "PCAN-Basic"),
    ("kvaser", NameError("name 'canGetNumberOfChannels' is not defined"), "CANlib"),  # canlib missing
])
def test_a_missing_vendor_library_names_it(monkeypatch, interface, error, library):
    message = _message(monkeypatch, interface, "0", error)
    assert library in message and "ip link" not in message and "found.." not in message


@pytest.mark.parametrize(("interface", "channel", "words"), [
    ("pcan", "PCAN_USBBUS1", "PCAN_USBBUS1 for the first"),
    ("kvaser", "0", "channel number"),
    ("slcan", "/dev/ttyACM0", "serial port"),
    ("virtual", "demo", "only a channel name"),
])
def test_each_interface_gets_its_own_hint_and_only_socketcan_ip_link(monkeypatch, interface, channel, words):
    message = _message(monkeypatch, interface, channel, can.CanInitializationError("adapter not found"))
    assert words in message and "ip link" not in message


def test_socketcan_without_its_device_gets_ip_link(monkeypatch):
    message = _message(monkeypatch, "socketcan", "can1", OSError(errno.ENODEV, "No such device"))
    assert "`ip link show can1`" in message and "sudo ip link set can1 up type can bitrate 1000000" in message


def test_a_system_without_socketcan_is_told_so(monkeypatch):
    message = _message(monkeypatch, "socketcan", "can0",
                       OSError(errno.EAFNOSUPPORT, "Address family not supported by protocol"))
    assert "no SocketCAN" in message and "modprobe" in message


def test_an_unknown_interface_lists_the_known_ones() -> None:
    cfg = AllegroCanConfig(interface="no-such-interface", channel="x")
    with pytest.raises(DeviceNotFoundError, match="python-can has no interface 'no-such-interface'; "
                                                  "it knows .*socketcan.*virtual"):
        AllegroCanHand("hand", cfg).connect()


def test_any_exception_from_an_interface_is_typed(monkeypatch):
    message = _message(monkeypatch, "neovi", "1", RuntimeError("driver crashed"))
    assert "driver installed" in message
    assert issubclass(DeviceNotFoundError, HandsdkError)
