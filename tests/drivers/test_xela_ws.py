"""XelaWsTactileArray against the emulated xela_server on loopback."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np
import pytest

from handsdk.backends import backend_class
from handsdk.drivers.xela_ws.config import XelaWsConfig
from handsdk.drivers.xela_ws.driver import XelaWsTactileArray
from handsdk.drivers.xela_ws.protocol import parse_message
from handsdk.interfaces import DeviceNotFoundError, ProtocolError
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


# -- issue 38 item 6: hostile, duplicated and late messages; a dead reader; one connection per URL
class Rising:
    """Counts that grow by one per broadcast, so an old broadcast is recognisable."""

    def __init__(self, n_taxels: int) -> None:
        self.n, self.k = n_taxels, 0

    def __call__(self) -> np.ndarray:
        self.k += 1
        return np.full((self.n, 3), 30000.0 + self.k)


@pytest.fixture
def manual():
    """A server that sends only when told to (broadcast(), send_*)."""
    emulator = XelaServerEmulator({1: ("uSPa44", Rising(16))})
    emulator.start(stream=False)
    yield emulator
    emulator.close()


def _connected(server: XelaServerEmulator) -> XelaWsTactileArray:
    """A module connected to a manual server (broadcasting until the connection has a reading)."""
    module = XelaWsTactileArray("tip", _config(server, sensor=1, model="uSPa44"))
    done = threading.Event()

    def keep_broadcasting() -> None:
        while not done.wait(0.01):
            server.broadcast()

    helper = threading.Thread(target=keep_broadcasting)
    helper.start()
    try:
        module.connect()
    finally:
        done.set()
        helper.join()
    return module


def _parses(text: str | bytes) -> bool:
    try:
        parse_message(text)
    except ProtocolError:
        return False
    return True


def test_hostile_messages_are_counted_and_the_reader_survives(manual):
    from handsdk.sim.emulators.xela_server import HOSTILE_MESSAGES

    module = _connected(manual)
    try:
        for name in HOSTILE_MESSAGES:
            manual.send_hostile(name)
            manual.broadcast()
            expected = manual.message_number
            assert wait_until(lambda n=expected: module.read().counts[0, 0] == 30000.0 + n), name
        assert module.bad_messages == sum(not _parses(text) for text in HOSTILE_MESSAGES.values())
        assert module.connection.failure is None
    finally:
        module.close()


def test_duplicated_and_late_broadcasts_are_dropped_and_counted(manual):
    module = _connected(manual)
    try:
        for _ in range(6):
            manual.broadcast()
        newest = 30000.0 + manual.message_number
        assert wait_until(lambda: module.read().counts[0, 0] == newest)
        manual.send_duplicate()
        manual.send_late(3)
        assert wait_until(lambda: module.stats.duplicates == 1 and module.stats.late == 1)
        assert module.read().counts[0, 0] == newest  # the late one did not replace the newest
        manual.broadcast()
        assert wait_until(lambda: module.read().counts[0, 0] == newest + 1)
    finally:
        module.close()


def test_each_frame_keeps_the_servers_time_beside_the_receive_time(server):
    with XelaWsTactileArray("tip", _config(server, sensor=2, model="uSPa44")) as module:
        frame = module.read()
    assert frame.device_time is not None and abs(frame.device_time - time.time()) < 60.0
    assert frame.timestamp != frame.device_time  # receive time, on the rig's (monotonic) clock


def test_a_reader_that_dies_is_a_fault_not_stale_data(server, monkeypatch):
    from handsdk.drivers.xela_ws import connection as connection_module
    from handsdk.interfaces import DeviceFaultError

    with XelaWsTactileArray("tip", _config(server)) as module:
        module.read()

        def broken(*args, **kwargs):
            raise RuntimeError("injected: a bug in the websocket library")

        monkeypatch.setattr(connection_module, "connect", broken)
        server.drop_clients()  # the reader reconnects, and dies on the injected bug
        assert wait_until(lambda: module.connection.failure is not None)
        with pytest.raises(DeviceFaultError, match="reader thread .* died"):
            module.read()
        with pytest.raises(DeviceFaultError, match="reader thread .* died"):
            module.tare(1)


def test_modules_of_one_rig_share_one_connection_and_one_parse(server):
    from handsdk.backends import RigResources

    resources = RigResources(config=None)
    modules = [XelaWsTactileArray.from_config(name, _config(server, sensor=sensor, model=model), resources)
               for name, sensor, model in [("a", 1, "uSCuAH"), ("b", 2, "uSPa44"), ("c", 1, "uSCuAH")]]
    try:
        for module in modules:
            module.connect()
        assert len({id(m.connection) for m in modules}) == 1
        assert wait_until(lambda: server.client_count == 1)
        before = modules[0].messages
        assert wait_until(lambda: modules[0].messages > before + 5)
        frames = [m.read() for m in modules]
        assert [f.counts.shape for f in frames] == [(30, 3), (16, 3), (30, 3)]
        modules[0].close()
        assert modules[1].read().counts.shape == (16, 3)  # the others still read
    finally:
        for module in modules:
            module.close()
    assert wait_until(lambda: server.client_count == 0)  # the last one closed the websocket
