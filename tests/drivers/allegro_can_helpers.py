"""Shared set-up for the Allegro CAN driver tests: a fresh virtual channel, emulator, hand."""

from __future__ import annotations

import itertools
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


class FlakyBus(can.BusABC):
    """A virtual bus whose sends raise ``can.CanError`` while ``failing`` is set."""

    def __init__(self, channel: str) -> None:
        self.inner = can.Bus(interface="virtual", channel=channel)
        self.failing = False
        super().__init__(channel=channel)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if self.failing:
            raise can.CanError("injected: transmit buffer full")
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return self.inner.recv(timeout), False

    def shutdown(self) -> None:
        self.inner.shutdown()
        super().shutdown()
