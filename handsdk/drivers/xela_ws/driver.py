"""``XelaWsTactileArray``: one XELA uSkin module, read from a running xela_server.

A background thread holds the websocket (the ``websockets`` sync client), parses each broadcast and
keeps the newest reading of the configured module; it reconnects with exponential backoff when the
server goes away. ``read()`` returns the newest reading, whose ``age`` says how stale it is.

>>> from handsdk.sim.emulators.xela_server import XelaServerEmulator
>>> server = XelaServerEmulator({1: "uSPa44"}); server.start()
>>> config = XelaWsConfig(url=server.url, sensor=1, model="uSPa44")
>>> with XelaWsTactileArray("palm", config) as module:
...     module.read().counts.shape
(16, 3)
>>> server.close()
"""

from __future__ import annotations

import logging
import threading
from typing import Any, ClassVar

import numpy as np
from websockets.exceptions import WebSocketException
from websockets.sync.client import connect

from handsdk.drivers.xela_ws.config import XelaWsConfig
from handsdk.drivers.xela_ws.protocol import XelaSensorReading, parse_message
from handsdk.interfaces.device import Clock
from handsdk.interfaces.errors import DeviceNotFoundError, DeviceTimeoutError, ProtocolError
from handsdk.interfaces.tactile import RawTactile, TactileArray
from handsdk.layouts import load_layout

logger = logging.getLogger(__name__)


class XelaWsTactileArray(TactileArray):
    """A XELA module through xela_server (reference/tactile.md 4.3)."""

    backend: ClassVar[str] = "xela_ws"
    Config = XelaWsConfig

    def __init__(self, name: str, config: XelaWsConfig, clock: Clock | None = None) -> None:
        super().__init__(name, load_layout(config.layout_name), clock)
        self.config = config
        self.messages = 0
        self.bad_messages = 0
        self.reconnects = 0
        self._latest: tuple[float, XelaSensorReading] | None = None
        self._last_read = -np.inf
        self._problem: str | None = None
        self._new = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    @classmethod
    def from_config(cls, name: str, config: XelaWsConfig, resources: Any) -> XelaWsTactileArray:
        return cls(name, config, resources.clock)

    def _connect(self) -> None:
        with self._new:
            self._latest, self._problem = None, None  # nothing from an earlier session counts
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name=f"xela-ws {self.config.url}", daemon=True)
        self._thread.start()
        with self._new:
            self._new.wait_for(lambda: self._latest is not None or self._problem is not None,
                               self.config.connect_timeout)
        if self._latest is None:
            self._close()
            why = self._problem or f"no reading of sensor {self.config.sensor} within {self.config.connect_timeout} s"
            raise DeviceNotFoundError(f"{self.label}: {why} from {self.config.url}. Is xela_server "
                                      f"running, and are the sensor number and model right?")

    def _close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=3.0)
            self._thread = None

    def _run(self) -> None:
        backoff = self.config.backoff_initial
        first = True
        while not self._stop.is_set():
            try:
                with connect(self.config.url, open_timeout=self.config.connect_timeout) as socket:
                    if not first:
                        self.reconnects += 1
                        logger.info("%s reconnected to %s", self.label, self.config.url)
                    first = False
                    backoff = self.config.backoff_initial
                    self._receive(socket)
            except (OSError, WebSocketException, TimeoutError) as err:
                logger.debug("%s: websocket %s: %s", self.label, self.config.url, err)
            if not self._stop.wait(backoff):
                backoff = min(2.0 * backoff, self.config.backoff_max)

    def _receive(self, socket: Any) -> None:
        while not self._stop.is_set():
            try:
                text = socket.recv(timeout=0.1)
            except TimeoutError:
                continue
            self._on_message(text)

    def _on_message(self, text: str | bytes) -> None:
        try:
            broadcast = parse_message(text)
        except ProtocolError as err:
            self.bad_messages += 1
            logger.warning("%s: dropped a message: %s", self.label, err)
            return
        if broadcast is None:
            return
        self.messages += 1
        reading = broadcast.sensors.get(self.config.sensor)
        if reading is None:
            return
        if reading.model != self.config.model or reading.counts.shape[0] != self.layout.n_taxels:
            with self._new:
                self._problem = (f"sensor {reading.sensor} reports model {reading.model!r} with "
                                 f"{reading.counts.shape[0]} taxels; configured {self.config.model!r} "
                                 f"({self.layout.n_taxels} taxels)")
                self._new.notify_all()
            return
        with self._new:
            self._latest = (self.clock.now(), reading)
            self._new.notify_all()

    def _read(self) -> RawTactile:
        with self._new:
            latest = self._latest
        if latest is None:
            raise DeviceTimeoutError(f"{self.label}: no reading yet from {self.config.url}")
        received, reading = latest
        self._last_read = received
        forces = reading.forces if self.config.use_server_forces else None
        return RawTactile(received, reading.counts, forces)

    def _wait_next(self) -> None:
        with self._new:
            fresh = self._new.wait_for(lambda: self._latest is not None and self._latest[0] > self._last_read,
                                       self.config.frame_timeout)
        if not fresh:
            raise DeviceTimeoutError(f"{self.label}: no new reading within {self.config.frame_timeout} s "
                                     f"from {self.config.url}")
