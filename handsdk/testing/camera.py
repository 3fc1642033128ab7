"""Conformance checks for the ``TactileCamera`` role, one promise each.

Run them all with :func:`check_camera`, or one by one; each raises
:class:`~handsdk.testing.force_torque.ConformanceError` naming the check and what broke. They take
a factory (some checks need a fresh, unconnected camera) and optionally ``advance``, which lets
time pass between reads (``rig.tick`` on a simulated or replayed rig; on hardware the camera
streams and the kit waits a frame period)::

    from handsdk.testing.camera import check_camera
    check_camera(lambda: DigitCamera("thumb", config))                     # doctest: +SKIP

The checks only read (and set the stream mode the camera is already in): keep the gel untouched.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from handsdk.interfaces import CameraImage, TactileCamera
from handsdk.testing.force_torque import (
    ConformanceError,
    device_failure,
    require_close_twice_and_context_manager,
    require_read_before_connect_raises,
)

Factory = Callable[[], TactileCamera]
Advance = Callable[[], None]

__all__ = ["CHECKS", "ConformanceError", "check_camera"]

_fail = device_failure


def _read(check: str, camera: TactileCamera) -> CameraImage:
    try:
        return camera.read()
    except Exception as err:
        raise _fail(check, camera, f"read() raised {type(err).__name__}: {err}") from err


def _wait(camera: TactileCamera, advance: Advance | None) -> None:
    if advance is not None:
        advance()
    else:
        time.sleep(1.0 / camera.stream_mode.fps / 2)


def _new_frames(check: str, camera: TactileCamera, advance: Advance | None, n: int,
                tries: int = 400) -> list[CameraImage]:
    """``n`` frames, each newer (by frame number) than the one before."""
    frames = [_read(check, camera)]
    for _ in range(tries):
        if len(frames) > n:
            break
        _wait(camera, advance)
        image = _read(check, camera)
        if image.frame_number != frames[-1].frame_number:
            frames.append(image)
    if len(frames) <= n:
        raise _fail(check, camera, f"gave {len(frames) - 1} new frames in {tries} waits, wanted {n}")
    return frames[1:]


def check_read_before_connect_raises(make: Factory, advance: Advance | None = None) -> None:
    """``read()`` on an unconnected camera raises ``NotConnectedError``."""
    require_read_before_connect_raises("check_read_before_connect_raises", make, lambda c: c.read())


def check_frames_have_the_stream_modes_shape(make: Factory, advance: Advance | None = None) -> None:
    """Frames are (rows, cols, 3) uint8 as the stream mode and orientation say; source and mode named."""
    with make() as camera:
        image = _read("check_frames_have_the_stream_modes_shape", camera)
        if image.image.shape != camera.frame_shape or image.image.dtype != np.uint8:
            raise _fail("check_frames_have_the_stream_modes_shape", camera,
                        f"gave {image.image.shape} {image.image.dtype}, expected {camera.frame_shape} uint8")
        if image.source != camera.name or image.stream_mode != camera.stream_mode.name:
            raise _fail("check_frames_have_the_stream_modes_shape", camera,
                        f"stamped source {image.source!r} mode {image.stream_mode!r}")
        camera.set_stream_mode(camera.stream_mode.name)  # the mode it is in is always accepted


def check_returned_frames_are_immutable(make: Factory, advance: Advance | None = None) -> None:
    """A returned image cannot be written to (it is shared with whoever else holds the frame)."""
    with make() as camera:
        for image in (_read("check_returned_frames_are_immutable", camera).image, camera.reference.image):
            try:
                image[0, 0, 0] = 1
            except ValueError:
                continue
            raise _fail("check_returned_frames_are_immutable", camera, "returned a writable image")


def check_timestamps_and_frame_numbers_increase(make: Factory, advance: Advance | None = None,
                                                n: int = 8) -> None:
    """New frames have increasing frame numbers and timestamps that never go back; age >= 0."""
    with make() as camera:
        frames = _new_frames("check_timestamps_and_frame_numbers_increase", camera, advance, n)
        for before, after in zip(frames, frames[1:], strict=False):
            if after.frame_number <= before.frame_number or after.timestamp < before.timestamp:
                raise _fail("check_timestamps_and_frame_numbers_increase", camera,
                            f"frame {after.frame_number} at {after.timestamp:.4f} s came after "
                            f"{before.frame_number} at {before.timestamp:.4f} s")
        if any(f.age < 0 for f in frames):
            raise _fail("check_timestamps_and_frame_numbers_increase", camera, "gave a negative age")
        skipped = frames[-1].frame_number - frames[0].frame_number - (len(frames) - 1)
        if camera.dropped_frames < 0 or skipped < 0:
            raise _fail("check_timestamps_and_frame_numbers_increase", camera, "counts negative drops")


def check_rate_matches_the_stream_mode(make: Factory, advance: Advance | None = None, n: int = 10) -> None:
    """Frame numbers advance at the stream mode's rate over the frames' timestamps (within 20 %)."""
    with make() as camera:
        frames = _new_frames("check_rate_matches_the_stream_mode", camera, advance, n)
        span = frames[-1].timestamp - frames[0].timestamp
        numbers = frames[-1].frame_number - frames[0].frame_number
        if span <= 0:
            raise _fail("check_rate_matches_the_stream_mode", camera, "gave new frames with no time between them")
        rate = numbers / span
        fps = camera.stream_mode.fps
        if not 0.8 * fps <= rate <= 1.2 * fps:
            raise _fail("check_rate_matches_the_stream_mode", camera,
                        f"numbers frames at {rate:.1f} /s, the stream mode says {fps}")


def check_reference_frame_is_taken_at_connect(make: Factory, advance: Advance | None = None) -> None:
    """After connect the reference is a frame of the stream's shape; take_reference() renews it."""
    with make() as camera:
        reference = camera.reference
        if reference.image.shape != camera.frame_shape:
            raise _fail("check_reference_frame_is_taken_at_connect", camera,
                        f"has a {reference.image.shape} reference, frames are {camera.frame_shape}")
        _wait(camera, advance)
        again = camera.take_reference()
        if camera.reference is not again or again.timestamp < reference.timestamp:
            raise _fail("check_reference_frame_is_taken_at_connect", camera, "take_reference() kept the old one")


def check_reconnect_after_close(make: Factory, advance: Advance | None = None) -> None:
    """A closed camera connects again and streams new frames, with a new reference."""
    camera = make()
    with camera:
        _read("check_reconnect_after_close", camera)
    try:
        camera.connect()
        _new_frames("check_reconnect_after_close", camera, advance, 2)
        camera.reference  # noqa: B018 (raises if missing)
    except ConformanceError:
        raise
    except Exception as err:
        raise _fail("check_reconnect_after_close", camera,
                    f"did not stream after reconnecting: {type(err).__name__}: {err}") from err
    finally:
        camera.close()


def check_close_twice_and_context_manager(make: Factory, advance: Advance | None = None) -> None:
    """The context manager connects and closes; ``close()`` may be called again; the reference
    is gone once closed."""
    require_close_twice_and_context_manager("check_close_twice_and_context_manager", make)
    camera = make()
    with camera:
        pass
    try:
        camera.reference  # noqa: B018
    except Exception:
        return
    raise _fail("check_close_twice_and_context_manager", camera, "kept a reference frame after close()")


CHECKS = (
    check_read_before_connect_raises,
    check_frames_have_the_stream_modes_shape,
    check_returned_frames_are_immutable,
    check_timestamps_and_frame_numbers_increase,
    check_rate_matches_the_stream_mode,
    check_reference_frame_is_taken_at_connect,
    check_reconnect_after_close,
    check_close_twice_and_context_manager,
)


def check_camera(make: Factory, advance: Advance | None = None) -> list[str]:
    """Run every check; returns their names. Raises :class:`ConformanceError` at the first failure."""
    for check in CHECKS:
        check(make, advance)
    return [c.__name__ for c in CHECKS]
