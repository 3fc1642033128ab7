"""Conformance checks for the ``Glove`` role, one promise each (as the tactile and F/T kits).

Each check takes a factory (some need a fresh, unconnected glove) and ``advance``, which lets time
pass between reads. The checks only read: nothing moves.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from handsdk.interfaces.glove import RAW_MAX, RAW_MIN, Glove, GloveFrame
from handsdk.testing.force_torque import (
    ConformanceError,
    device_failure,
    require_close_twice_and_context_manager,
    require_read_before_connect_raises,
)
from handsdk.testing.immutability import sample_mutation

Factory = Callable[[], Glove]
Advance = Callable[[], None]

__all__ = ["CHECKS", "ConformanceError", "check_glove"]


def _pass_time(advance: Advance | None) -> None:
    if advance is not None:
        advance()
    else:
        time.sleep(0.01)


def _read(check: str, glove: Glove) -> GloveFrame:
    try:
        return glove.read()
    except Exception as err:
        raise device_failure(check, glove, f"read() raised {type(err).__name__}: {err}") from err


def check_read_before_connect_raises(make: Factory, advance: Advance | None = None) -> None:
    """``read()`` on an unconnected glove raises ``NotConnectedError``."""
    require_read_before_connect_raises("check_read_before_connect_raises", make, lambda g: g.read())


def check_spec_is_consistent(make: Factory, advance: Advance | None = None) -> None:
    """Sensor names are unique; gain and offset are finite, one per sensor, gains non-zero."""
    glove = make()
    spec = glove.spec
    n = spec.n_sensors
    if len(set(spec.sensor_names)) != n:
        raise device_failure("check_spec_is_consistent", glove, "has duplicate sensor names")
    for what, arr in (("gain", spec.gain), ("offset", spec.offset)):
        if np.shape(arr) != (n,) or not np.all(np.isfinite(arr)):
            raise device_failure("check_spec_is_consistent", glove, f"spec.{what} is not ({n},) finite")
    if np.any(spec.gain == 0):
        raise device_failure("check_spec_is_consistent", glove, "has a zero gain")


def check_frame_shape_and_values(make: Factory, advance: Advance | None = None) -> None:
    """Raw counts are (n,) inside 1..255; angles are the calibration of the raw counts."""
    glove = make()
    with glove:
        frame = _read("check_frame_shape_and_values", glove)
        n = glove.spec.n_sensors
        if frame.raw.shape != (n,) or frame.angles.shape != (n,):
            raise device_failure("check_frame_shape_and_values", glove, f"frame is not ({n},)")
        if np.any(frame.raw < RAW_MIN) or np.any(frame.raw > RAW_MAX):
            raise device_failure("check_frame_shape_and_values", glove, "raw counts outside 1..255")
        if not np.allclose(frame.angles, glove.spec.to_angles(frame.raw)):
            raise device_failure("check_frame_shape_and_values", glove, "angles are not the calibrated raw counts")
        if frame.source != glove.name or not frame.age >= 0:
            raise device_failure("check_frame_shape_and_values", glove, "has a wrong source or a negative age")


def check_timestamps_advance(make: Factory, advance: Advance | None = None, tries: int = 50) -> None:
    """Timestamps never go back, and a later one arrives as time passes."""
    glove = make()
    with glove:
        first = last = _read("check_timestamps_advance", glove).timestamp
        for _ in range(tries):
            _pass_time(advance)
            t = _read("check_timestamps_advance", glove).timestamp
            if t < last:
                raise device_failure("check_timestamps_advance", glove, f"timestamp went back {last} -> {t}")
            last = t
            if t > first:
                return
        raise device_failure("check_timestamps_advance", glove, f"no new frame in {tries} waits")


def check_returned_frames_never_change(make: Factory, advance: Advance | None = None) -> None:
    """A returned frame is read-only and stays as it was while later frames arrive."""
    glove = make()
    with glove:
        broken = sample_mutation(glove.read, lambda: _pass_time(advance))
        if broken:
            raise device_failure("check_returned_frames_never_change", glove, broken)


def check_close_twice_and_context_manager(make: Factory, advance: Advance | None = None) -> None:
    """The context manager connects and closes; ``close()`` may be called again."""
    require_close_twice_and_context_manager("check_close_twice_and_context_manager", make)


CHECKS = (check_read_before_connect_raises, check_spec_is_consistent, check_frame_shape_and_values,
          check_timestamps_advance, check_returned_frames_never_change, check_close_twice_and_context_manager)


def check_glove(make: Factory, advance: Advance | None = None) -> list[str]:
    """Run every check; raises :class:`ConformanceError` at the first broken promise, else returns
    the names of the checks that passed."""
    for check in CHECKS:
        check(make, advance)
    return [c.__name__ for c in CHECKS]
