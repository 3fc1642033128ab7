"""Conformance checks for the ``Stage`` role, one promise each (Gymnasium's env checker).

Run them all with :func:`check_stage`, or one by one; each raises
:class:`~handsdk.testing.force_torque.ConformanceError` naming the check and what broke. They take a
factory (checks need fresh devices) and optionally ``advance``, which lets simulated time pass while
a move runs (``rig.tick``); without it moves wait with the stage's own ``wait_idle()``::

    from handsdk.testing.stage import check_stage
    check_stage(lambda: rig.stage, advance=rig.tick)    # doctest: +SKIP

>>> from handsdk.testing.fakes import FakeStage
>>> len(check_stage(FakeStage))
12

The checks home the stage and make moves of ``step`` (2 mm by default) inside its soft limits,
stopping some of them halfway with ``stop()`` and with ``close()``: clear the stage's travel before
running them on hardware.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from handsdk.interfaces import NotActiveError, SafetyLimitError, Stage
from handsdk.interfaces.samples import FloatArray
from handsdk.testing.force_torque import (
    ConformanceError,
    device_failure,
    require_close_twice_and_context_manager,
    require_read_before_connect_raises,
)
from handsdk.testing.immutability import sample_mutation

Factory = Callable[[], Stage]
Advance = Callable[[], None]

__all__ = ["CHECKS", "ConformanceError", "check_stage"]

STEP = 0.002  # m, the size of the kit's moves


_fail = device_failure


def _settle(check: str, stage: Stage, advance: Advance | None, max_ticks: int = 20000) -> None:
    """Wait until idle: by ticking ``advance`` when given, else with ``wait_idle()``."""
    try:
        if advance is None:
            stage.wait_idle(timeout=30.0)
            return
        for _ in range(max_ticks):
            if stage.is_idle():
                return
            advance()
    except Exception as err:
        raise _fail(check, stage, f"failed while waiting for idle: {type(err).__name__}: {err}") from err
    raise _fail(check, stage, f"still moving after {max_ticks} ticks")


def _homed(check: str, stage: Stage, advance: Advance | None) -> FloatArray:
    """Activate, home, wait; returns the position after homing."""
    try:
        stage.activate()
        stage.home(wait=advance is None)
    except Exception as err:
        raise _fail(check, stage, f"could not activate and home: {type(err).__name__}: {err}") from err
    _settle(check, stage, advance)
    return stage.position()


def _target_near(stage: Stage, origin: FloatArray) -> FloatArray:
    """A point ``STEP`` (per axis, 1x 2x 3x) from ``origin``, turned inwards where it would leave the
    soft limits."""
    spec = stage.spec
    delta = STEP * np.array([1.0, 2.0, 3.0]) / 3.0
    up = origin + delta
    target = np.where(up <= spec.upper, up, origin - delta)
    return np.asarray(np.round(target / spec.resolution) * spec.resolution)


def _move(check: str, stage: Stage, target: FloatArray, advance: Advance | None) -> FloatArray:
    try:
        sent = stage.move_to(target, wait=advance is None)
    except Exception as err:
        raise _fail(check, stage, f"move_to({target.tolist()}) raised {type(err).__name__}: {err}") from err
    _settle(check, stage, advance)
    return np.asarray(sent)


def check_spec_is_sane(make: Factory, advance: Advance | None = None) -> None:
    """Limits are ordered, resolution is 0.1 mm or finer, speed is positive (known unconnected)."""
    stage = make()
    spec = stage.spec
    if spec.lower.shape != (3,) or spec.upper.shape != (3,) or not np.all(spec.lower < spec.upper):
        raise _fail("check_spec_is_sane", stage, f"has limits {spec.lower} .. {spec.upper}")
    if not 0 < spec.resolution <= 1e-4:
        raise _fail("check_spec_is_sane", stage, f"has resolution {spec.resolution} m, not in (0, 0.1 mm]")
    if not spec.max_speed > 0:
        raise _fail("check_spec_is_sane", stage, f"has max_speed {spec.max_speed}")


def check_move_before_activate_raises(make: Factory, advance: Advance | None = None) -> None:
    """``move_to()`` on a connected but inactive stage raises :class:`NotActiveError`."""
    with make() as stage:
        try:
            stage.move_to(stage.position())
        except NotActiveError:
            return
        except Exception as err:
            raise _fail("check_move_before_activate_raises", stage,
                        f"raised {type(err).__name__} instead of NotActiveError") from err
        raise _fail("check_move_before_activate_raises", stage, "moved before activate()")


def check_home_makes_it_homed_and_idle(make: Factory, advance: Advance | None = None) -> None:
    """After ``home()`` the stage is idle, homed, and inside its soft limits."""
    with make() as stage:
        position = _homed("check_home_makes_it_homed_and_idle", stage, advance)
        state = stage.read()
        if not (state.is_idle and state.is_homed):
            raise _fail("check_home_makes_it_homed_and_idle", stage,
                        f"is idle={state.is_idle} homed={state.is_homed} after homing")
        spec = stage.spec
        if np.any(position < spec.lower - spec.resolution) or np.any(position > spec.upper + spec.resolution):
            raise _fail("check_home_makes_it_homed_and_idle", stage, f"homed to {position.tolist()}, "
                        f"outside {spec.lower.tolist()} .. {spec.upper.tolist()}")


def check_move_to_reaches_the_target(make: Factory, advance: Advance | None = None) -> None:
    """An absolute move ends within one resolution step of the target, and returns what it sent."""
    with make() as stage:
        origin = _homed("check_move_to_reaches_the_target", stage, advance)
        target = _target_near(stage, origin)
        sent = _move("check_move_to_reaches_the_target", stage, target, advance)
        if not np.allclose(sent, target, atol=stage.spec.resolution / 2):
            raise _fail("check_move_to_reaches_the_target", stage,
                        f"reported sending {sent.tolist()} for {target.tolist()}")
        reached = stage.position()
        if not np.allclose(reached, target, atol=stage.spec.resolution * 1.01):
            raise _fail("check_move_to_reaches_the_target", stage,
                        f"ended at {reached.tolist()} m for a target {target.tolist()} m")


def check_move_by_is_relative(make: Factory, advance: Advance | None = None) -> None:
    """``move_by(d)`` ends at the position before plus ``d``."""
    with make() as stage:
        origin = _homed("check_move_by_is_relative", stage, advance)
        delta = _target_near(stage, origin) - origin
        try:
            stage.move_by(delta, wait=advance is None)
        except Exception as err:
            raise _fail("check_move_by_is_relative", stage, f"move_by raised {type(err).__name__}: {err}") from err
        _settle("check_move_by_is_relative", stage, advance)
        reached = stage.position()
        if not np.allclose(reached, origin + delta, atol=stage.spec.resolution * 1.01):
            raise _fail("check_move_by_is_relative", stage,
                        f"moved by {(reached - origin).tolist()} m, asked {delta.tolist()} m")


def check_limits_refuse_and_nothing_moves(make: Factory, advance: Advance | None = None) -> None:
    """A target outside the soft limits, or not finite, raises :class:`SafetyLimitError`, and the
    stage stays where it was."""
    with make() as stage:
        origin = _homed("check_limits_refuse_and_nothing_moves", stage, advance)
        spec = stage.spec
        for bad in (spec.upper + 10 * spec.resolution + STEP, spec.lower - STEP,
                    np.array([np.nan, 0.0, 0.0]), np.zeros(2)):
            try:
                stage.move_to(bad, wait=False)
            except SafetyLimitError:
                pass
            except Exception as err:
                raise _fail("check_limits_refuse_and_nothing_moves", stage,
                            f"raised {type(err).__name__} for {bad.tolist()}, not SafetyLimitError") from err
            else:
                raise _fail("check_limits_refuse_and_nothing_moves", stage, f"accepted target {bad.tolist()}")
        _settle("check_limits_refuse_and_nothing_moves", stage, advance)
        if not np.allclose(stage.position(), origin, atol=spec.resolution):
            raise _fail("check_limits_refuse_and_nothing_moves", stage,
                        f"moved from {origin.tolist()} to {stage.position().tolist()} after refusals")


def check_state_is_stamped(make: Factory, advance: Advance | None = None, n: int = 5) -> None:
    """States carry the stage's name, finite (3,) positions, non-decreasing timestamps, age >= 0."""
    with make() as stage:
        last = -np.inf
        for _ in range(n):
            state = stage.read()
            if state.source != stage.name:
                raise _fail("check_state_is_stamped", stage, f"stamped source {state.source!r}")
            if state.position.shape != (3,) or not np.all(np.isfinite(state.position)):
                raise _fail("check_state_is_stamped", stage, f"gave position {state.position!r}")
            if state.timestamp < last or state.age < 0:
                raise _fail("check_state_is_stamped", stage,
                            f"gave timestamp {state.timestamp} after {last}, age {state.age}")
            last = state.timestamp
            if advance is not None:
                advance()


def check_returned_states_never_change(make: Factory, advance: Advance | None = None) -> None:
    """A returned state is read-only and stays as it was while later states arrive."""
    with make() as stage:
        broken = sample_mutation(stage.read, advance if advance is not None else (lambda: time.sleep(0.01)))
        if broken:
            raise _fail("check_returned_states_never_change", stage, broken)


def _pause(stage: Stage, seconds: float, advance: Advance | None, max_ticks: int = 20000) -> None:
    """Let ``seconds`` of the stage's time pass: by ticking ``advance`` when given, else sleeping."""
    if advance is None:
        time.sleep(seconds)
        return
    start = stage.clock.now()
    for _ in range(max_ticks):
        if stage.clock.now() - start >= seconds:
            return
        advance()


def _start_move(check: str, stage: Stage, advance: Advance | None) -> tuple[FloatArray, FloatArray, bool]:
    """Home, then start a ``STEP`` move without waiting: (origin, target, still moving). A stage
    that is not moving any more must already be at the target (it arrives at once)."""
    origin = _homed(check, stage, advance)
    target = _target_near(stage, origin)
    try:
        stage.move_to(target, wait=False)
        if advance is not None:
            advance()
        state = stage.read()
    except Exception as err:
        raise _fail(check, stage, f"move_to({target.tolist()}, wait=False) raised "
                    f"{type(err).__name__}: {err}") from err
    if state.is_idle and not np.allclose(state.position, target, atol=stage.spec.resolution * 1.01):
        raise _fail(check, stage, f"is idle at {state.position.tolist()} right after a move to "
                    f"{target.tolist()} began")
    return origin, target, not state.is_idle


def _travel_time(stage: Stage, origin: FloatArray, target: FloatArray) -> float:
    """s the whole move takes at the stage's speed, with a margin."""
    return 1.5 * float(np.linalg.norm(target - origin)) / stage.spec.max_speed + 0.1


def check_stop_halts_a_move(make: Factory, advance: Advance | None = None) -> None:
    """``stop()`` during a move leaves the stage idle short of the target, between start and target,
    and there it stays; the stage moves normally afterwards."""
    name = "check_stop_halts_a_move"
    with make() as stage:
        origin, target, moving = _start_move(name, stage, advance)
        try:
            stage.stop(wait=advance is None)
        except Exception as err:
            raise _fail(name, stage, f"stop() raised {type(err).__name__}: {err}") from err
        _settle(name, stage, advance)
        stopped = stage.position()
        tolerance = stage.spec.resolution * 1.01
        if moving:
            if np.allclose(stopped, target, atol=tolerance):
                raise _fail(name, stage, f"went on to the target {target.tolist()} after stop()")
            low, high = np.minimum(origin, target) - tolerance, np.maximum(origin, target) + tolerance
            if np.any(stopped < low) or np.any(stopped > high):
                raise _fail(name, stage, f"stopped at {stopped.tolist()}, off the way from "
                            f"{origin.tolist()} to {target.tolist()}")
        _pause(stage, _travel_time(stage, origin, target), advance)
        state = stage.read()
        if not state.is_idle or not np.allclose(state.position, stopped, atol=tolerance):
            raise _fail(name, stage, f"moved on after stop(): {stopped.tolist()} -> "
                        f"{state.position.tolist()} (idle={state.is_idle})")
        _move(name, stage, origin, advance)
        if not np.allclose(stage.position(), origin, atol=tolerance):
            raise _fail(name, stage, f"did not move back to {origin.tolist()} after stop()")


def check_close_stops_a_move(make: Factory, advance: Advance | None = None) -> None:
    """``close()`` during a move stops the stage: reconnected after the move would have ended, it is
    idle and short of the target."""
    name = "check_close_stops_a_move"
    stage = make()
    try:
        stage.connect()
        origin, target, moving = _start_move(name, stage, advance)
        try:
            stage.close()
        except Exception as err:
            raise _fail(name, stage, f"close() during a move raised {type(err).__name__}: {err}") from err
        if not moving:
            return  # it arrived at once: nothing left to stop
        _pause(stage, _travel_time(stage, origin, target), advance)
        stage.connect()
        state = stage.read()
        if not state.is_idle:
            raise _fail(name, stage, f"is still moving (at {state.position.tolist()}) after close()")
        if np.allclose(state.position, target, atol=stage.spec.resolution * 1.01):
            raise _fail(name, stage, f"went on to the target {target.tolist()} after close()")
    finally:
        stage.close()


def check_read_before_connect_raises(make: Factory, advance: Advance | None = None) -> None:
    """``read()`` on an unconnected stage raises ``NotConnectedError``."""
    require_read_before_connect_raises("check_read_before_connect_raises", make, lambda s: s.read())


def check_close_twice_and_context_manager(make: Factory, advance: Advance | None = None) -> None:
    """The context manager connects and closes; ``close()`` may be called again."""
    require_close_twice_and_context_manager("check_close_twice_and_context_manager", make)


CHECKS = (
    check_spec_is_sane,
    check_read_before_connect_raises,
    check_move_before_activate_raises,
    check_home_makes_it_homed_and_idle,
    check_move_to_reaches_the_target,
    check_move_by_is_relative,
    check_limits_refuse_and_nothing_moves,
    check_state_is_stamped,
    check_returned_states_never_change,
    check_close_twice_and_context_manager,
    check_stop_halts_a_move,
    check_close_stops_a_move,
)


def check_stage(make: Factory, advance: Advance | None = None) -> list[str]:
    """Run every check; returns their names. Raises :class:`ConformanceError` at the first failure."""
    for check in CHECKS:
        check(make, advance)
    return [c.__name__ for c in CHECKS]
