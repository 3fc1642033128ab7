"""The ``Glove`` role: a data glove's sensors, raw and as angles (seed 000, seed 004: CyberGlove).

The 22-sensor CyberGlove has three flexion sensors per finger, four abductions, palm arch and two
wrist sensors (seed 000 Sec. III-B; the order below is the ROS drivers', reference
``stage_twendy.md`` C). Sensor bytes run 1..255 (0 terminates a frame); the glove does not
calibrate itself: angle = raw * gain + offset per sensor (VirtualHand ``.cal`` files, reference C).

``read()`` is the same for every backend (a serial driver, a replayed stream, the simulated
operator): it checks the frame, converts raw to angles with the glove's calibration and stamps
the age; backends implement ``_read()`` only.

This module imports nothing from drivers/, sim/ or replay/.
"""

from __future__ import annotations

from abc import abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from handsdk.interfaces.device import Clock, Device
from handsdk.interfaces.errors import ConfigurationError, ProtocolError
from handsdk.interfaces.samples import FloatArray, stamped

CYBERGLOVE_22 = (
    "thumb_rotate", "thumb_mpj", "thumb_ij", "thumb_ab",
    "index_mpj", "index_pij", "index_dij",
    "middle_mpj", "middle_pij", "middle_dij", "middle_index_ab",
    "ring_mpj", "ring_pij", "ring_dij", "ring_middle_ab",
    "pinkie_mpj", "pinkie_pij", "pinkie_dij", "pinkie_ring_ab",
    "palm_arch", "wrist_pitch", "wrist_yaw",
)
RAW_MIN, RAW_MAX = 1, 255  # reference C: 0 is the frame terminator


def _frozen(values: object) -> FloatArray:
    out = np.array(values, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class GloveSpec:
    """Sensor names and the calibration raw -> rad (``angle = raw * gain + offset``)."""

    model: str
    sensor_names: tuple[str, ...]
    gain: FloatArray  # rad per count
    offset: FloatArray  # rad

    @property
    def n_sensors(self) -> int:
        return len(self.sensor_names)

    def index(self, name: str) -> int:
        try:
            return self.sensor_names.index(name)
        except ValueError as err:
            raise ConfigurationError(f"glove {self.model} has no sensor {name!r}") from err

    def to_angles(self, raw: FloatArray) -> FloatArray:
        return np.asarray(raw * self.gain + self.offset, dtype=np.float64)

    def to_raw(self, angles: FloatArray) -> FloatArray:
        """The raw bytes that read as ``angles`` (rounded, within 1..255)."""
        return np.clip(np.rint((np.asarray(angles) - self.offset) / self.gain), RAW_MIN, RAW_MAX)


def cyberglove_22(gain: float = 4.0 / 254, offset: float = -2.0) -> GloveSpec:
    """A 22-sensor CyberGlove with one nominal calibration for every sensor: -2 to +2 rad over the
    byte's range (0.9 degrees a count), so abductions read both ways and a sum of two sensors can
    reach every TWENDY-ONE motor posture (an estimate; a user's ``.cal`` replaces it)."""
    n = len(CYBERGLOVE_22)
    return GloveSpec("cyberglove_22", CYBERGLOVE_22, _frozen(np.full(n, gain)), _frozen(np.full(n, offset)))


@dataclass(frozen=True, slots=True)
class GloveFrame:
    """One reading of a data glove.

    Attributes:
        raw: (n_sensors,) counts as the glove reports them, 1..255.
        angles: (n_sensors,) rad, after the glove's calibration.
    """

    timestamp: float
    source: str
    raw: FloatArray
    angles: FloatArray
    age: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "raw", _frozen(self.raw))
        object.__setattr__(self, "angles", _frozen(self.angles))


class Glove(Device):
    """A data glove streaming finger flexions and abductions."""

    role: ClassVar[str] = "glove"

    def __init__(self, name: str, spec: GloveSpec, clock: Clock | None = None) -> None:
        super().__init__(name, clock)
        self._spec = spec

    @property
    def spec(self) -> GloveSpec:
        return self._spec

    def read(self) -> GloveFrame:
        """The newest frame, raw and in rad, with its age.

        Raises:
            ProtocolError: a frame of the wrong size or with bytes outside 1..255.
        """
        self._require_connected()
        timestamp, raw = self._read()
        values = np.asarray(raw, dtype=np.float64)
        if values.shape != (self._spec.n_sensors,):
            raise ProtocolError(f"{self.label} returned {values.shape} sensors, expected ({self._spec.n_sensors},)")
        if not np.all((values >= RAW_MIN) & (values <= RAW_MAX)):
            raise ProtocolError(f"{self.label} returned bytes outside {RAW_MIN}..{RAW_MAX}")
        frame = GloveFrame(timestamp, self.name, values, self._spec.to_angles(values))
        return stamped(frame, self.clock.now())

    @abstractmethod
    def _read(self) -> tuple[float, FloatArray]:
        """(timestamp, raw counts (n_sensors,)) of the newest frame."""
