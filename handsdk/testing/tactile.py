"""Conformance checks for the ``TactileArray`` role, one promise each (Gymnasium's env checker).

Run them all with :func:`check_tactile_array`, or one by one; each raises
:class:`~handsdk.testing.force_torque.ConformanceError` naming the check and what broke. They take a
factory (some checks need a fresh, unconnected array) and optionally ``advance``, which lets time
pass between reads (``rig.tick`` on a simulated rig; on hardware the array streams and the kit
waits)::

    from handsdk.testing.tactile import check_tactile_array
    check_tactile_array(lambda: rig.tactile["index"], advance=rig.tick)    # doctest: +SKIP

>>> from handsdk.testing.fakes import FakeTactileArray
>>> len(check_tactile_array(FakeTactileArray))
9

The checks only read and tare: nothing moves. Keep the array unloaded while they run.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from handsdk.interfaces import TactileArray, TactileFrame
from handsdk.testing.force_torque import (
    ConformanceError,
    device_failure,
    require_close_twice_and_context_manager,
    require_read_before_connect_raises,
)
from handsdk.testing.immutability import sample_mutation

Factory = Callable[[], TactileArray]
Advance = Callable[[], None]

__all__ = ["CHECKS", "ConformanceError", "check_tactile_array"]


_fail = device_failure


def _read(check: str, array: TactileArray) -> TactileFrame:
    try:
        return array.read()
    except Exception as err:
        raise _fail(check, array, f"read() raised {type(err).__name__}: {err}") from err


def _let_time_pass(advance: Advance | None) -> None:
    if advance is not None:
        advance()
    else:
        time.sleep(0.005)


def check_read_before_connect_raises(make: Factory, advance: Advance | None = None) -> None:
    """``read()`` on an unconnected array raises ``NotConnectedError``."""
    require_read_before_connect_raises("check_read_before_connect_raises", make, lambda a: a.read())


def check_layout_is_consistent(make: Factory, advance: Advance | None = None) -> None:
    """The layout (known before connecting) has unique cells inside its grid, and the grid a CNN
    takes round-trips the taxels."""
    array = make()
    layout = array.layout
    rows, cols = layout.grid_shape
    cells = layout.cells
    if cells.shape != (layout.n_taxels, 2) or layout.n_taxels < 1:
        raise _fail("check_layout_is_consistent", array, f"has cells of shape {cells.shape}")
    if np.any(cells < 0) or np.any(cells[:, 0] >= rows) or np.any(cells[:, 1] >= cols):
        raise _fail("check_layout_is_consistent", array, f"has cells outside its {rows}x{cols} grid")
    if int(layout.mask.sum()) != layout.n_taxels:
        raise _fail("check_layout_is_consistent", array, "has two taxels in one cell")
    values = np.arange(layout.n_taxels * 3, dtype=np.float64).reshape(-1, 3)
    if not np.array_equal(layout.from_grid(layout.to_grid(values)), values):
        raise _fail("check_layout_is_consistent", array, "does not round-trip through to_grid/from_grid")


def check_frame_shape_and_values(make: Factory, advance: Advance | None = None) -> None:
    """Counts and forces are finite (n_taxels, 3) float64, counts inside the chip's range."""
    with make() as array:
        frame = _read("check_frame_shape_and_values", array)
        expected = (array.layout.n_taxels, 3)
        for name, values in (("counts", frame.counts), ("forces", frame.forces)):
            if values.shape != expected or values.dtype != np.float64:
                raise _fail("check_frame_shape_and_values", array,
                            f"gave {name} {values.shape} {values.dtype}, expected {expected} float64")
            if not np.all(np.isfinite(values)):
                raise _fail("check_frame_shape_and_values", array, f"gave non-finite {name}")
        low, high = array.layout.saturation_counts
        if np.any(frame.counts < low) or np.any(frame.counts > high):
            raise _fail("check_frame_shape_and_values", array,
                        f"gave counts {frame.counts.min():.0f}..{frame.counts.max():.0f} outside "
                        f"the chip's {low:.0f}..{high:.0f}")


def check_frame_names_source_and_layout(make: Factory, advance: Advance | None = None) -> None:
    """``TactileFrame.source`` is the array's name and ``layout`` its layout's name."""
    with make() as array:
        frame = _read("check_frame_names_source_and_layout", array)
        if frame.source != array.name:
            raise _fail("check_frame_names_source_and_layout", array,
                        f"stamped source {frame.source!r}, not {array.name!r}")
        if frame.layout != array.layout.name:
            raise _fail("check_frame_names_source_and_layout", array,
                        f"stamped layout {frame.layout!r}, not {array.layout.name!r}")


def check_timestamps_do_not_go_back(make: Factory, advance: Advance | None = None, n: int = 10) -> None:
    """Successive frames' timestamps never decrease; age is never negative."""
    with make() as array:
        last = -np.inf
        for _ in range(n):
            frame = _read("check_timestamps_do_not_go_back", array)
            if frame.timestamp < last:
                raise _fail("check_timestamps_do_not_go_back", array,
                            f"went back in time: {frame.timestamp:.6f} s after {last:.6f} s")
            if frame.age < 0:
                raise _fail("check_timestamps_do_not_go_back", array, f"gave age {frame.age} s")
            last = frame.timestamp
            _let_time_pass(advance)


def check_new_frames_arrive(make: Factory, advance: Advance | None = None, tries: int = 200) -> None:
    """As time passes, a frame with a later timestamp arrives (the stream is alive)."""
    with make() as array:
        first = _read("check_new_frames_arrive", array).timestamp
        for _ in range(tries):
            _let_time_pass(advance)
            if _read("check_new_frames_arrive", array).timestamp > first:
                return
        raise _fail("check_new_frames_arrive", array, f"gave no newer frame after {tries} waits")


def check_tare_zeroes_an_unloaded_array(make: Factory, advance: Advance | None = None,
                                        tolerance: float = 0.25) -> None:
    """``tare()`` returns a finite (n_taxels, 3) baseline, and unloaded forces are then near zero
    (median |force| under ``tolerance`` N)."""
    with make() as array:
        try:
            baseline = np.asarray(array.tare(n_samples=3))
        except Exception as err:
            raise _fail("check_tare_zeroes_an_unloaded_array", array,
                        f"tare() raised {type(err).__name__}: {err}") from err
        if baseline.shape != (array.layout.n_taxels, 3) or not np.all(np.isfinite(baseline)):
            raise _fail("check_tare_zeroes_an_unloaded_array", array,
                        f"tare() returned {baseline.shape}, not finite (n_taxels, 3)")
        frame = _read("check_tare_zeroes_an_unloaded_array", array)
        median = float(np.median(np.abs(frame.forces)))
        if median > tolerance:
            raise _fail("check_tare_zeroes_an_unloaded_array", array,
                        f"reads median |force| {median:.3f} N after tare (unloaded?), over {tolerance} N")


def check_returned_frames_never_change(make: Factory, advance: Advance | None = None) -> None:
    """A returned frame is read-only and stays as it was while later frames arrive."""
    with make() as array:
        broken = sample_mutation(lambda: _read("check_returned_frames_never_change", array),
                                 lambda: _let_time_pass(advance))
        if broken:
            raise _fail("check_returned_frames_never_change", array, broken)


def check_close_twice_and_context_manager(make: Factory, advance: Advance | None = None) -> None:
    """The context manager connects and closes; ``close()`` may be called again."""
    require_close_twice_and_context_manager("check_close_twice_and_context_manager", make)


CHECKS = (
    check_read_before_connect_raises,
    check_layout_is_consistent,
    check_frame_shape_and_values,
    check_frame_names_source_and_layout,
    check_timestamps_do_not_go_back,
    check_new_frames_arrive,
    check_tare_zeroes_an_unloaded_array,
    check_returned_frames_never_change,
    check_close_twice_and_context_manager,
)


def check_tactile_array(make: Factory, advance: Advance | None = None) -> list[str]:
    """Run every check; returns their names. Raises :class:`ConformanceError` at the first failure."""
    for check in CHECKS:
        check(make, advance)
    return [c.__name__ for c in CHECKS]
