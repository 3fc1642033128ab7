"""Conformance checks for the ``ForceTorque`` role, one promise each (Gymnasium's env checker).

Run them all with :func:`check_force_torque`, or one by one; each raises
:class:`ConformanceError` naming the check and what broke. They need a factory, because some
checks need a fresh, unconnected device, and optionally ``advance`` to let time pass between
reads (``rig.tick`` on a simulated or replayed rig; nothing on hardware, which streams)::

    from handsdk.testing.force_torque import check_force_torque
    check_force_torque(lambda: rig.force_torque["index"], advance=rig.tick)    # doctest: +SKIP

The checks only read and tare: nothing moves. :func:`device_failure`,
:func:`require_read_before_connect_raises` and :func:`require_close_twice_and_context_manager`
hold the lifecycle promises every role shares, for the other roles' kits to reuse.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

import numpy as np

from handsdk.interfaces import Device, ForceTorque, NotConnectedError, State, Wrench
from handsdk.interfaces.errors import HandsdkError
from handsdk.testing.immutability import sample_mutation

Factory = Callable[[], ForceTorque]
Advance = Callable[[], None]
D = TypeVar("D", bound=Device)


class ConformanceError(HandsdkError, AssertionError):
    """A backend broke a promise of its interface; the message names the check."""


def device_failure(check: str, device: Device, what: str) -> ConformanceError:
    """The error of ``check`` on ``device``: ``"<check>: <role 'name' (backend)> <what>"``."""
    return ConformanceError(f"{check}: {device.label} {what}")


_fail = device_failure


def _closed(device: Device) -> bool:
    """Read afresh on each call: ``__exit__`` changes the state behind the type checker's back."""
    return device.state is State.CLOSED


def require_read_before_connect_raises(check: str, make: Callable[[], D], read: Callable[[D], object]) -> None:
    """Any role: ``read(device)`` on a fresh, closed device raises :class:`NotConnectedError`."""
    device = make()
    if not _closed(device):
        device.close()
    try:
        read(device)
    except NotConnectedError:
        return
    except Exception as err:
        raise device_failure(check, device, f"raised {type(err).__name__} instead of NotConnectedError") from err
    raise device_failure(check, device, "returned a reading before connect()")


def require_close_twice_and_context_manager(check: str, make: Callable[[], Device]) -> None:
    """Any role: the context manager connects and closes; ``close()`` may be called again."""
    device = make()
    with device:
        if _closed(device):
            raise device_failure(check, device, "is not connected inside `with`")
    if not _closed(device):
        raise device_failure(check, device, "is still open after `with`")
    try:
        device.close()
    except Exception as err:
        raise device_failure(check, device, f"second close() raised {err!r}") from err


def _read(check: str, ft: ForceTorque) -> Wrench:
    try:
        return ft.read()
    except Exception as err:
        raise _fail(check, ft, f"read() raised {type(err).__name__}: {err}") from err


def check_read_before_connect_raises(make: Factory, advance: Advance | None = None) -> None:
    """``read()`` on an unconnected sensor raises :class:`NotConnectedError`."""
    require_read_before_connect_raises("check_read_before_connect_raises", make, lambda ft: ft.read())


def check_wrench_is_finite_3_plus_3(make: Factory, advance: Advance | None = None) -> None:
    """Force and torque are (3,) finite float arrays."""
    with make() as ft:
        w = _read("check_wrench_is_finite_3_plus_3", ft)
        for name, v in (("force", w.force), ("torque", w.torque)):
            if v.shape != (3,) or v.dtype != np.float64:
                raise _fail("check_wrench_is_finite_3_plus_3", ft, f"gave {name} {v.shape} {v.dtype}")
            if not np.all(np.isfinite(v)):
                raise _fail("check_wrench_is_finite_3_plus_3", ft, f"gave a non-finite {name} {v.tolist()}")


def check_timestamps_do_not_go_back(make: Factory, advance: Advance | None = None, n: int = 10) -> None:
    """Successive readings' timestamps never decrease; age is never negative."""
    with make() as ft:
        last = -np.inf
        for _ in range(n):
            w = _read("check_timestamps_do_not_go_back", ft)
            if w.timestamp < last:
                raise _fail("check_timestamps_do_not_go_back", ft,
                            f"went back in time: {w.timestamp:.6f} s after {last:.6f} s")
            if w.age < 0:
                raise _fail("check_timestamps_do_not_go_back", ft, f"gave age {w.age} s")
            last = w.timestamp
            if advance is not None:
                advance()


def check_source_is_the_device(make: Factory, advance: Advance | None = None) -> None:
    """``Wrench.source`` is the device's name."""
    with make() as ft:
        w = _read("check_source_is_the_device", ft)
        if w.source != ft.name:
            raise _fail("check_source_is_the_device", ft, f"stamped source {w.source!r}, not {ft.name!r}")


def check_tare_removes_the_bias(make: Factory, advance: Advance | None = None) -> None:
    """``tare()`` returns a finite (6,) bias, and a reading of the same sample has it removed."""
    with make() as ft:
        before = _read("check_tare_removes_the_bias", ft)
        bias = np.asarray(ft.tare(n_samples=3))
        if bias.shape != (6,) or not np.all(np.isfinite(bias)):
            raise _fail("check_tare_removes_the_bias", ft, f"tare() returned {bias!r}, not 6 finite values")
        after = _read("check_tare_removes_the_bias", ft)
        if after.timestamp == before.timestamp and not np.allclose(after.vector, before.vector - bias, atol=1e-9):
            raise _fail("check_tare_removes_the_bias", ft,
                        f"read {after.vector.tolist()} after tare, expected {(before.vector - bias).tolist()}")


def check_returned_wrenches_never_change(make: Factory, advance: Advance | None = None) -> None:
    """A returned wrench is read-only and stays as it was while later readings arrive."""
    with make() as ft:
        broken = sample_mutation(lambda: _read("check_returned_wrenches_never_change", ft),
                                 advance if advance is not None else (lambda: time.sleep(0.005)))
        if broken:
            raise _fail("check_returned_wrenches_never_change", ft, broken)


def check_close_twice_and_context_manager(make: Factory, advance: Advance | None = None) -> None:
    """The context manager connects and closes; ``close()`` may be called again."""
    require_close_twice_and_context_manager("check_close_twice_and_context_manager", make)


CHECKS = (
    check_read_before_connect_raises,
    check_wrench_is_finite_3_plus_3,
    check_timestamps_do_not_go_back,
    check_source_is_the_device,
    check_tare_removes_the_bias,
    check_returned_wrenches_never_change,
    check_close_twice_and_context_manager,
)


def check_force_torque(make: Factory, advance: Advance | None = None) -> list[str]:
    """Run every check; returns their names. Raises :class:`ConformanceError` at the first failure."""
    for check in CHECKS:
        check(make, advance)
    return [c.__name__ for c in CHECKS]
