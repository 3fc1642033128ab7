"""``XelaWsTactileArray``: one XELA uSkin module, read from a running xela_server.

The websocket, its reader thread and the parsing live in a
:class:`~handsdk.drivers.xela_ws.connection.XelaConnection`, one per server URL, shared by every
module of a rig (through the rig's resources, keyed by URL): each broadcast is parsed once for all
of them. ``read()`` returns this module's newest reading, whose ``age`` says how stale it is and
whose ``device_time`` is the server's own ``time`` field; it raises :class:`DeviceFaultError` once
the reader thread has died, never a reading that can no longer change.

>>> from handsdk.sim.emulators.xela_server import XelaServerEmulator
>>> server = XelaServerEmulator({1: "uSPa44"}); server.start()
>>> config = XelaWsConfig(url=server.url, sensor=1, model="uSPa44")
>>> with XelaWsTactileArray("palm", config) as module:
...     module.read().counts.shape
(16, 3)
>>> server.close()
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from handsdk.drivers.xela_ws.config import XelaWsConfig
from handsdk.drivers.xela_ws.connection import Received, XelaConnection, XelaStats
from handsdk.interfaces.device import Clock
from handsdk.interfaces.errors import DeviceFaultError, DeviceNotFoundError, DeviceTimeoutError, ProtocolError
from handsdk.interfaces.tactile import RawTactile, TactileArray
from handsdk.layouts import load_layout


def connection_for(config: XelaWsConfig, clock: Clock | None = None) -> XelaConnection:
    """A new connection to ``config.url`` with the module's timeouts and backoff."""
    return XelaConnection(config.url, open_timeout=config.connect_timeout,
                          backoff_initial=config.backoff_initial, backoff_max=config.backoff_max,
                          clock=clock)


class XelaWsTactileArray(TactileArray):
    """A XELA module through xela_server (reference/tactile.md 4.3).

    Args:
        name: array name in the rig.
        config: server URL, module position number, model.
        clock: stamps receive times (the connection's clock when one is given).
        connection: a shared connection to ``config.url`` (several modules on one server); made
            here if None.
    """

    backend: ClassVar[str] = "xela_ws"
    Config = XelaWsConfig

    def __init__(self, name: str, config: XelaWsConfig, clock: Clock | None = None,
                 connection: XelaConnection | None = None) -> None:
        super().__init__(name, load_layout(config.layout_name), clock)
        self.config = config
        self.connection = connection if connection is not None else connection_for(config, self.clock)
        self._last_read = -np.inf

    @classmethod
    def from_config(cls, name: str, config: XelaWsConfig, resources: Any) -> XelaWsTactileArray:
        connection = resources.get_or_create(f"xela_ws:{config.url}",
                                             lambda: connection_for(config, resources.clock))
        return cls(name, config, resources.clock, connection)

    @property
    def stats(self) -> XelaStats:
        """Messages accepted and dropped on this module's connection (shared with its server's
        other modules)."""
        return self.connection.stats

    @property
    def messages(self) -> int:
        return self.stats.messages

    @property
    def bad_messages(self) -> int:
        return self.stats.bad

    @property
    def reconnects(self) -> int:
        return self.stats.reconnects

    # -- lifecycle ----------------------------------------------------------------------------
    def _connect(self) -> None:
        self._last_read = -np.inf
        self.connection.acquire()
        cfg, connection = self.config, self.connection
        connection.wait_for(lambda: connection.latest(cfg.sensor) is not None, cfg.connect_timeout)
        latest = connection.latest(cfg.sensor)
        why = connection.failure
        if latest is not None and why is None:
            why = self._mismatch(latest)
            if why is None:
                return
        connection.release()
        why = why or f"no reading of sensor {cfg.sensor} within {cfg.connect_timeout} s"
        raise DeviceNotFoundError(f"{self.label}: {why} from {cfg.url}. Is xela_server running, "
                                  f"and are the sensor number and model right?")

    def _close(self) -> None:
        self.connection.release()

    def _mismatch(self, latest: Received) -> str | None:
        reading = latest.reading
        if reading.model == self.config.model and reading.counts.shape[0] == self.layout.n_taxels:
            return None
        return (f"sensor {reading.sensor} reports model {reading.model!r} with {reading.counts.shape[0]} "
                f"taxels; configured {self.config.model!r} ({self.layout.n_taxels} taxels)")

    # -- reading ------------------------------------------------------------------------------
    def _newest(self) -> Received:
        failure = self.connection.failure
        if failure is not None:
            raise DeviceFaultError(f"{self.label}: {failure} (server {self.config.url}); close() "
                                   f"and connect() again")
        latest = self.connection.latest(self.config.sensor)
        if latest is None:
            raise DeviceTimeoutError(f"{self.label}: no reading yet from {self.config.url}")
        return latest

    def _read(self) -> RawTactile:
        latest = self._newest()
        mismatch = self._mismatch(latest)
        if mismatch is not None:
            raise ProtocolError(f"{self.label}: {mismatch}")
        reading = latest.reading
        self._last_read = latest.received
        forces = reading.forces if self.config.use_server_forces else None
        return RawTactile(latest.received, reading.counts, forces, reading.time)

    def _wait_next(self) -> None:
        sensor, last = self.config.sensor, self._last_read
        fresh = self.connection.wait_for(
            lambda: (item := self.connection.latest(sensor)) is not None and item.received > last,
            self.config.frame_timeout)
        self._newest()  # a dead reader is a fault, not a timeout
        if not fresh:
            raise DeviceTimeoutError(f"{self.label}: no new reading within {self.config.frame_timeout} s "
                                     f"from {self.config.url}")
