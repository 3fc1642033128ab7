"""An emulated xela_server on loopback: the websocket JSON of reference/tactile.md 4.3.

Each module has a position number, a XELA model string and a counts source (any callable returning
(n_taxels, 3) counts; at rest by default). The server sends ``{"message": "Welcome"}`` to each new
client, then broadcasts one JSON object per period to all clients (:meth:`start`), or one per
:meth:`broadcast` call. Faults, on demand: malformed messages (:meth:`send_raw`), valid JSON with
hostile values (:meth:`send_hostile`, one of :data:`HOSTILE_MESSAGES`), a broadcast sent twice
(:meth:`send_duplicate`), an old broadcast sent late (:meth:`send_late`), dropped clients
(:meth:`drop_clients`), a server that goes away and comes back (:meth:`stop_server`, :meth:`start`).

The JSON is written by :func:`handsdk.drivers.xela_ws.protocol.format_message`, the table the client
parses with. Loopback only.

>>> server = XelaServerEmulator({1: "uSCuAH"})
>>> server.start(); server.url.startswith("ws://127.0.0.1:")
True
>>> server.close()
"""

from __future__ import annotations

import collections
import json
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


def _entry(**fields: object) -> dict[str, object]:
    """A sensor entry, valid but for the fields given."""
    return {"time": 1.0, "sensor": "1", "model": "uSPa44", "taxels": 1, "data": "7FFF,8000,7530", **fields}


def _message(**entries: object) -> str:
    return json.dumps({"message": 10**9, "type": "routine", **entries})


# Valid JSON (but the last), hostile values: a client must count each as a bad message or parse it,
# never die on it. Integers over 4300 digits are written as text: int -> str refuses them.
HOSTILE_MESSAGES: dict[str, str | bytes] = {
    "unicode_digit_key": _message(**{"\u00b2": _entry(), "\u0663": _entry()}),  # '²', Arabic-Indic 3
    "huge_taxels": _message(**{"1": _entry(taxels=10**300)}),  # OverflowError in float()
    "huge_time": _message(**{"1": _entry(time=10**400)}),
    "huge_calibrated": _message(**{"1": _entry(calibrated=[1.0, 2.0, 10**400])}),
    "over_4300_digits": '{"message": 1, "1": {"model": "uSPa44", "taxels": ' + "9" * 4400 + ', "data": "1,2,3"}}',
    "huge_message_number": json.dumps({"message": 10**500}),
    "nan_time": '{"message": 1, "1": {"time": NaN, "model": "uSPa44", "taxels": 1, "data": "1,2,3"}}',
    "float_taxels": _message(**{"1": _entry(taxels=1.0)}),
    "negative_taxels": _message(**{"1": _entry(taxels=-3)}),
    "unicode_hex": _message(**{"1": _entry(data="\u0661\u0662,2,3")}),  # int('١٢', 16) == 18
    "underscore_hex": _message(**{"1": _entry(data="7_FFF,8000,7530")}),
    "data_of_objects": _message(**{"1": _entry(data=[{}, [], None])}),
    "deep_nesting": '{"message": 1, "1": ' + "[" * 100_000 + "]" * 100_000 + "}",
    "sensor_twice": '{"message": 1, "1": ' + json.dumps(_entry()) + ', "01": ' + json.dumps(_entry()) + "}",
    "not_an_object": "[1, 2, 3]",
    "bad_utf8": b'{"message": 1, "\xff\xfe": 1}',  # a binary frame that is not UTF-8
}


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
        self.sent: collections.deque[str] = collections.deque(maxlen=64)  # recent broadcasts, newest last
        self._clients: set[ServerConnection] = set()
        self._lock = threading.Lock()
        self._server: Server | None = None
        self._threads: list[threading.Thread] = []
        self._stop = threading.Event()

    @property
    def client_count(self) -> int:
        """Websocket clients connected now."""
        with self._lock:
            return len(self._clients)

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
        text = format_message(self.message_number, self.readings())
        self.sent.append(text)
        self.send_raw(text)

    def send_duplicate(self) -> None:
        """Send the newest broadcast again, as is (its message number repeats)."""
        if self.sent:
            self.send_raw(self.sent[-1])

    def send_late(self, messages_ago: int = 5) -> None:
        """Send the broadcast from ``messages_ago`` broadcasts back again (it arrives late)."""
        if self.sent:
            self.send_raw(self.sent[-min(messages_ago + 1, len(self.sent))])

    def send_hostile(self, name: str) -> None:
        """Send one of :data:`HOSTILE_MESSAGES`."""
        self.send_raw(HOSTILE_MESSAGES[name])

    def send_raw(self, text: str | bytes) -> None:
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
