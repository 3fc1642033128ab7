"""Shared set-up for the Allegro CAN driver tests: a fresh virtual channel, emulator, hand."""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable

import can

from handsdk.drivers.allegro_can import AllegroCanConfig, AllegroCanHand
from handsdk.sim.emulators.allegro_can import AllegroCanEmulator, HandPlant, StaticPlant

_counter = itertools.count()


def fresh_channel() -> str:
    return f"allegro-test-{next(_counter)}"


def make_pair(plant: HandPlant | None = None, emulator_kwargs: dict | None = None,
              **config: object) -> tuple[AllegroCanEmulator, AllegroCanHand]:
    """A running emulator and an unconnected hand on a private virtual channel."""
    channel = fresh_channel()
    emulator = AllegroCanEmulator(channel=channel, plant=plant or StaticPlant(),
                                  **(emulator_kwargs or {})).start()
    # a loaded test machine holds threads up for 100s of ms: tests not about stalls allow 1 s
    config.setdefault("stall_fault_s", 1.0)
    cfg = AllegroCanConfig(interface="virtual", channel=channel, foreign_listen_s=0.01,
                           connect_timeout_s=1.0, **config)  # type: ignore[arg-type]
    return emulator, AllegroCanHand("hand", cfg)


def wait_until(predicate: Callable[[], bool], timeout: float = 3.0) -> bool:
    """Poll ``predicate`` until true (behaviour, never a timing assertion)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.002)
    return predicate()


class ManualClock:
    """A hand clock that moves only when the test says: watchdogs judged on it are deterministic."""

    def __init__(self) -> None:
        self.t = 0.0

    def now(self) -> float:
        return self.t


class FlakyBus(can.BusABC):
    """A virtual bus with faults on demand: sends raise ``can.CanError`` while ``failing`` is set;
    :meth:`hold` stalls the reader (its next receive blocks until :meth:`release`, while frames
    queue in the bus, as on a host that did not schedule the driver's thread); ``on_send`` sees
    every frame sent, before it goes out."""

    def __init__(self, channel: str) -> None:
        self.inner = can.Bus(interface="virtual", channel=channel)
        self.failing = False
        self.on_send: Callable[[can.Message], None] | None = None
        self.holding = threading.Event()  # set while a receive is held
        self._hold = False
        self._released = threading.Event()
        super().__init__(channel=channel)

    def hold(self) -> None:
        """Stall the next receive until :meth:`release` (wait for ``holding`` to know it began)."""
        self._released.clear()
        self._hold = True

    def release(self) -> None:
        self._hold = False
        self._released.set()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.on_send is not None:
            self.on_send(msg)
        if self.failing:
            raise can.CanError("injected: transmit buffer full")
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        if self._hold:
            self.holding.set()
            self._released.wait()
            self.holding.clear()
        return self.inner.recv(timeout), False

    def shutdown(self) -> None:
        self.release()
        self.inner.shutdown()
        super().shutdown()
