"""``XyzSerialStage``: a three-axis stage on a serial port, Zaber ASCII or GRBL by configuration.

The :class:`~handsdk.interfaces.stage.Stage` base enforces soft limits and resolution before a
protocol client sees a move, and confirms where a waited move ended; a client
(:class:`~.zaber_client.ZaberClient`, :class:`~.grbl_client.GrblClient`) turns metres into its
device's units and each protocol's errors into typed ones (Zaber ``RJ`` -> ``ZaberRejectedError``,
fault flags -> ``DeviceFaultError``; Grbl ``error:N`` -> ``GrblError``, ``ALARM`` ->
``GrblAlarmError``; a reply that never comes -> ``DeviceTimeoutError``). Closing stops the stage.

>>> from handsdk.sim.emulators.xyz_stage import ZaberEmulator
>>> emulator = ZaberEmulator(); emulator.start()
>>> with XyzSerialStage("stage", XyzSerialStageConfig(protocol="zaber", port=emulator.path)) as stage:
...     _ = stage.activate(); stage.home()
...     stage.move_to([0.001, 0.002, 0.003]).tolist()
[0.001, 0.002, 0.003]
>>> emulator.close()
"""

from __future__ import annotations

import logging
from typing import Any, ClassVar, Protocol

from handsdk.drivers._serial import LinePort, ReconnectingPort
from handsdk.drivers.xyz_stage.config import XyzSerialStageConfig
from handsdk.drivers.xyz_stage.grbl_client import GrblClient
from handsdk.drivers.xyz_stage.zaber_client import ZaberClient
from handsdk.interfaces.device import Clock
from handsdk.interfaces.samples import FloatArray, StageState
from handsdk.interfaces.specs import StageSpec, frozen_array
from handsdk.interfaces.stage import Stage

logger = logging.getLogger(__name__)


class StageClient(Protocol):
    """What a protocol client does; positions in m."""

    def connect(self) -> None: ...

    def home(self) -> None: ...

    def move_to(self, position: FloatArray) -> None: ...

    def stop(self) -> None:
        """Halt every axis where it is and drop queued moves."""
        ...

    def status(self) -> tuple[FloatArray, bool, bool]:
        """(position (3,) m, is_idle, is_homed)."""
        ...


class XyzSerialStage(Stage):
    """A serial XYZ stage, Zaber ASCII or GRBL (``config.protocol``)."""

    backend: ClassVar[str] = "xyz_stage"
    Config = XyzSerialStageConfig

    def __init__(self, name: str, config: XyzSerialStageConfig, clock: Clock | None = None) -> None:
        spec = StageSpec(frozen_array(config.lower), frozen_array(config.upper), config.resolution,
                         config.max_speed)
        super().__init__(name, spec, clock)
        self.config = config
        port = ReconnectingPort(config.port, config.baudrate, timeout=0.02,
                                dsrdtr_off=config.protocol == "grbl")
        self._lines = LinePort(port)
        client_class = ZaberClient if config.protocol == "zaber" else GrblClient
        self._client: ZaberClient | GrblClient = client_class(self._lines, config, self.label)

    @classmethod
    def from_config(cls, name: str, config: XyzSerialStageConfig, resources: Any) -> XyzSerialStage:
        return cls(name, config, resources.clock)

    @property
    def client(self) -> ZaberClient | GrblClient:
        """The protocol client (for protocol-specific commands)."""
        return self._client

    def _connect(self) -> None:
        self._lines.port.open()
        try:
            if self.config.protocol == "zaber":
                self._lines.clear()
            self._client.connect()
        except Exception:
            self._lines.port.close()
            raise

    def _close(self) -> None:
        self._lines.port.close()

    def _state_now(self) -> StageState:
        position, idle, homed = self._client.status()
        return StageState(self.clock.now(), self.name, position, idle, homed)

    def _home(self) -> None:
        self._client.home()

    def _move_to(self, position: FloatArray) -> None:
        self._client.move_to(position)

    def _stop(self) -> None:
        self._client.stop()
