"""XelaWsTactileArray against the emulated xela_server on loopback."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest

from handsdk.backends import backend_class
from handsdk.drivers.xela_ws.config import XelaWsConfig
from handsdk.drivers.xela_ws.driver import XelaWsTactileArray
from handsdk.interfaces import DeviceNotFoundError
from handsdk.sim.emulators.xela_server import XelaServerEmulator
from handsdk.testing.tactile import check_tactile_array


def wait_until(condition: Callable[[], bool], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


@pytest.fixture
def server():
    pressed = np.tile([32768.0, 32768.0, 30000.0], (16, 1))
    pressed[5, 2] += 5000.0  # 1 N on taxel 5 at the nominal 5000 counts/N
    emulator = XelaServerEmulator({1: "uSCuAH", 2: ("uSPa44", lambda: pressed)}, rate_hz=200)
    emulator.start()
    yield emulator
    emulator.close()


def _config(server: XelaServerEmulator, **kw) -> XelaWsConfig:
    return XelaWsConfig(url=server.url, backoff_initial=0.02, backoff_max=0.1, **kw)


def test_reads_one_module_with_its_layout(server):
    with XelaWsTactileArray("phalanx", _config(server, sensor=2, model="uSPa44")) as module:
        frame = module.read()
        assert module.layout.name == "xela_uspa44_16" and frame.counts.shape == (16, 3)
        assert frame.forces[5, 2] == pytest.approx(1.0) and frame.forces[4, 2] == pytest.approx(0.0)


def test_server_forces_used_when_sent():
    emulator = XelaServerEmulator({1: "uSPa46"}, calibrated=True)
    emulator.start()
    try:
        with XelaWsTactileArray("palm", XelaWsConfig(url=emulator.url, model="uSPa46")) as module:
            assert module.read().forces.shape == (24, 3)
    finally:
        emulator.close()


def test_wrong_model_is_refused(server):
    module = XelaWsTactileArray("tip", _config(server, sensor=1, model="uSPa44", connect_timeout=1.0))
    with pytest.raises(DeviceNotFoundError, match="reports model 'uSCuAH'"):
        module.connect()


def test_no_server_is_not_found():
    emulator = XelaServerEmulator({1: "uSCuAH"})
    emulator.start()
    url = emulator.url
    emulator.close()
    with pytest.raises(DeviceNotFoundError, match="xela_server running"):
        XelaWsTactileArray("tip", XelaWsConfig(url=url, connect_timeout=0.3)).connect()


def test_malformed_messages_are_dropped_and_counted(server):
    with XelaWsTactileArray("tip", _config(server)) as module:
        server.send_raw("{not json")
        server.send_raw('{"message": 5, "1": {"model": "uSCuAH", "taxels": 30, "data": "1,2"}}')
        assert wait_until(lambda: module.bad_messages >= 2)
        assert module.read().counts.shape == (30, 3)


def test_reconnects_after_the_server_restarts(server):
    with XelaWsTactileArray("tip", _config(server)) as module:
        server.stop_server()
        last = module.read().timestamp
        server.start()
        assert wait_until(lambda: module.reconnects >= 1 and module.read().timestamp > last)


def test_registered():
    assert backend_class("tactile", "xela_ws") is XelaWsTactileArray


def test_conformance_kit(server):
    assert len(check_tactile_array(lambda: XelaWsTactileArray("tip", _config(server)))) == 9


def test_reconnecting_the_same_array_waits_for_fresh_readings(server):
    module = XelaWsTactileArray("tip", _config(server, connect_timeout=0.3))
    with module:
        module.read()
    server.stop_server()
    with pytest.raises(DeviceNotFoundError):
        module.connect()


def test_rig_configuration_with_these_backends_validates():
    from handsdk.config import parse_rig_config
    from handsdk.interfaces import ConfigurationError

    config = parse_rig_config({
        "backend": "mujoco",
        "stage": {"backend": "xyz_stage", "protocol": "grbl", "port": "/dev/ttyACM0"},
        "tactile": {"index": {"backend": "uskin_serial", "port": "/dev/ttyUSB0", "sensor_id": 0},
                    "palm": {"backend": "xela_ws", "sensor": 51, "model": "uSPa46"}},
    })
    assert config.device_config("tactile", "palm").layout_name == "xela_uspa46_24"
    with pytest.raises(ConfigurationError, match="tactile.index.sensor_id"):
        parse_rig_config({"tactile": {"index": {"backend": "uskin_serial", "port": "x", "sensor_id": 300}}})


def test_unknown_model_needs_an_explicit_layout():
    with pytest.raises(ValueError, match="no layout for XELA model 'uSPrDS'"):
        XelaWsConfig(model="uSPrDS")
    assert XelaWsConfig(model="uSPrDS", layout="xela_uspa44_16").layout_name == "xela_uspa44_16"
