"""An emulated xela_server on loopback: the websocket JSON of reference/tactile.md 4.3.

Each module has a position number, a XELA model string and a counts source (any callable returning
(n_taxels, 3) counts; at rest by default). The server sends ``{"message": "Welcome"}`` to each new
client, then broadcasts one JSON object per period to all clients (:meth:`start`), or one per
:meth:`broadcast` call. Faults: malformed messages (:meth:`send_raw`), dropped clients
(:meth:`drop_clients`), a server that goes away and comes back (:meth:`stop_server`, :meth:`start`).

The JSON is written by :func:`handsdk.drivers.xela_ws.protocol.format_message`, the table the client
parses with. Loopback only.

>>> server = XelaServerEmulator({1: "uSCuAH"})
>>> server.start(); server.url.startswith("ws://127.0.0.1:")
True
>>> server.close()
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt
from websockets.exceptions import WebSocketException
from websockets.sync.server import Server, ServerConnection, serve

from handsdk.drivers.xela_ws.protocol import XelaSensorReading, format_message, layout_for_model
from handsdk.layouts import load_layout

logger = logging.getLogger(__name__)

CountsSource = Callable[[], npt.ArrayLike]


def _constant(counts: np.ndarray) -> CountsSource:
    """A source that always reads ``counts`` (a sensor at rest)."""
    return lambda: counts


class XelaServerEmulator:
    """Args:
        sensors: position number -> model string, or (model string, counts source).
        rate_hz: broadcasts per second when started.
        calibrated: also send ``"calibrated"`` forces (nominal layout sensitivity).
        port: TCP port on 127.0.0.1; 0 picks a free one (kept across restarts).
    """

    def __init__(self, sensors: Mapping[int, str | tuple[str, CountsSource]], rate_hz: float = 200.0,
                 calibrated: bool = False, port: int = 0) -> None:
        self.sensors: dict[int, tuple[str, CountsSource]] = {}
        for number, spec in sensors.items():
            model, source = (spec, None) if isinstance(spec, str) else spec
            layout = load_layout(layout_for_model(model))
            rest = np.tile(layout.rest_counts, (layout.n_taxels, 1))
            self.sensors[number] = (model, source if source is not None else _constant(rest))
        self.rate_hz = rate_hz
        self.calibrated = calibrated
        self.port = port
        self.message_number = 0
        self._clients: set[ServerConnection] = set()
        self._lock = threading.Lock()
        self._server: Server | None = None
        self._threads: list[threading.Thread] = []
        self._stop = threading.Event()

    @property
    def url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    def start(self, stream: bool = True) -> None:
        """Start serving (and broadcasting at ``rate_hz`` if ``stream``)."""
        self._stop.clear()
        self._server = serve(self._handler, "127.0.0.1", self.port)
        self.port = self._server.socket.getsockname()[1]
        self._threads = [threading.Thread(target=self._server.serve_forever, name="xela-server", daemon=True)]
        if stream:
            self._threads.append(threading.Thread(target=self._stream, name="xela-broadcast", daemon=True))
        for thread in self._threads:
            thread.start()

    def _handler(self, connection: ServerConnection) -> None:
        connection.send('{"message": "Welcome"}')
        with self._lock:
            self._clients.add(connection)
        try:
            for _ in connection:  # xela_server ignores what clients send
                pass
        except WebSocketException:
            pass
        finally:
            with self._lock:
                self._clients.discard(connection)

    def _stream(self) -> None:
        period = 1.0 / self.rate_hz
        while not self._stop.wait(period):
            self.broadcast()

    def readings(self) -> list[XelaSensorReading]:
        now = time.time()
        out = []
        for number, (model, source) in self.sensors.items():
            counts = np.asarray(source(), dtype=np.float64)
            forces = None
            if self.calibrated:
                layout = load_layout(layout_for_model(model))
                forces = (counts - layout.rest_counts) / layout.counts_per_newton
            out.append(XelaSensorReading(number, model, now, counts, forces))
        return out

    def broadcast(self) -> None:
        """Send one broadcast to every client."""
        self.message_number += 1
        self.send_raw(format_message(self.message_number, self.readings()))

    def send_raw(self, text: str) -> None:
        """Send ``text`` as is to every client (malformed JSON, a wrong model...)."""
        with self._lock:
            clients = list(self._clients)
        for client in clients:
            try:
                client.send(text)
            except (WebSocketException, OSError):
                pass

    def drop_clients(self) -> None:
        """Close every client connection (the server keeps running)."""
        with self._lock:
            clients = list(self._clients)
        for client in clients:
            client.close()

    def stop_server(self) -> None:
        """Stop serving; clients lose their connection. :meth:`start` brings it back on the same port."""
        self._stop.set()
        if self._server is not None:
            self._server.shutdown()
            self._server = None
        self.drop_clients()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._threads = []

    def close(self) -> None:
        self.stop_server()

    def __enter__(self) -> XelaServerEmulator:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
