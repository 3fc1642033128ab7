"""The Hand conformance kit: small named checks, one promise each, run against any ``Hand``.

In the spirit of Gymnasium's ``check_env``: each check states one promise of the
:class:`~handsdk.interfaces.Hand` interface and fails with a message saying what broke. Only the
public ``Hand`` interface is used, so the same kit runs on the MuJoCo hand, a replay, the CAN
driver against its emulator, and real hardware (``handsdk check allegro``). Moves are gentle: a
few hundredths of a radian on the chosen joints, always towards the middle of their range.

>>> from handsdk.testing.fakes import FakeHand, ManualClock
>>> clock = ManualClock()  # time passes when the kit advances it, not with the machine's speed
>>> report = check_hand(FakeHand(clock=clock), advance=clock.tick)
>>> report.passed, len(report.results)
(True, 13)

Imports only ``handsdk.interfaces``.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from handsdk.interfaces import (
    Hand,
    JointTarget,
    NotActiveError,
    SafetyLimitError,
    State,
)
from handsdk.testing.immutability import sample_mutation

logger = logging.getLogger(__name__)

Advance = Callable[[], None]


class HandCheckError(AssertionError):
    """At least one conformance check failed; the message lists them."""


@dataclass(frozen=True)
class CheckResult:
    name: str
    passed: bool
    message: str = ""


@dataclass(frozen=True)
class HandReport:
    """What :func:`check_hand` found, check by check."""

    hand: str
    results: tuple[CheckResult, ...]

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def failures(self) -> tuple[CheckResult, ...]:
        return tuple(r for r in self.results if not r.passed)

    def __str__(self) -> str:
        lines = [f"conformance of {self.hand}:"]
        for r in self.results:
            lines.append(f"  {'PASS' if r.passed else 'FAIL'}  {r.name}" + (f": {r.message}" if r.message else ""))
        lines.append(f"{sum(r.passed for r in self.results)}/{len(self.results)} checks passed")
        return "\n".join(lines)

    def raise_if_failed(self) -> None:
        if not self.passed:
            raise HandCheckError(str(self))


@dataclass
class _Context:
    hand: Hand
    advance: Advance
    joints: tuple[int, ...]
    amplitude: float
    settle_steps: int
    position_margin: float
    notes: dict[str, str] = field(default_factory=dict)


def _fail(message: str) -> None:
    raise AssertionError(message)


# -- the checks -----------------------------------------------------------------------------------
def check_spec(ctx: _Context) -> None:
    """The spec is consistent: names unique, lower < upper, positive torque limits and step."""
    spec, n = ctx.hand.spec, ctx.hand.spec.n_joints
    if len(set(spec.joint_names)) != n:
        _fail(f"joint names are not unique: {spec.joint_names}")
    for what, arr in (("lower", spec.lower), ("upper", spec.upper), ("torque_limits", spec.torque_limits)):
        if np.shape(arr) != (n,):
            _fail(f"spec.{what} has shape {np.shape(arr)}, expected ({n},)")
    if not np.all(np.asarray(spec.lower) < np.asarray(spec.upper)):
        bad = [spec.joint_names[i] for i in np.flatnonzero(~(np.asarray(spec.lower) < np.asarray(spec.upper)))]
        _fail(f"spec.lower is not below spec.upper at {bad}")
    if not np.all(np.asarray(spec.torque_limits) > 0) or not spec.max_step > 0:
        _fail("spec.torque_limits and spec.max_step must be > 0")
    if any(not 0 <= j < n for j in spec.active_joints):
        _fail(f"spec.active_joints {spec.active_joints} has indices outside 0..{n - 1}")


def check_read(ctx: _Context) -> None:
    """After connect, read() gives finite (n,) positions and velocities inside the limits, age >= 0."""
    state = ctx.hand.read()
    n, spec = ctx.hand.spec.n_joints, ctx.hand.spec
    if state.positions.shape != (n,) or state.velocities.shape != (n,):
        _fail(f"read() gave positions {state.positions.shape}, velocities {state.velocities.shape}; expected ({n},)")
    if not (np.all(np.isfinite(state.positions)) and np.all(np.isfinite(state.velocities))):
        _fail("read() gave non-finite positions or velocities")
    outside = (state.positions < spec.lower - ctx.position_margin) | (state.positions > spec.upper + ctx.position_margin)
    if outside.any():
        _fail(f"positions outside the joint limits (+-{ctx.position_margin} rad) at "
              f"{[spec.joint_names[i] for i in np.flatnonzero(outside)]}")
    if not state.age >= 0 or not np.isfinite(state.timestamp):
        _fail(f"read() gave timestamp {state.timestamp}, age {state.age}; expected finite and age >= 0")


def check_command_before_activate(ctx: _Context) -> None:
    """command() before activate() raises NotActiveError."""
    try:
        ctx.hand.command(JointTarget(ctx.hand.read().positions))
    except NotActiveError:
        return
    _fail("command() before activate() did not raise NotActiveError")


def check_rejects_non_finite(ctx: _Context) -> None:
    """A NaN or infinite target raises SafetyLimitError and nothing is sent."""
    hand = ctx.hand
    for bad in (np.nan, np.inf):
        before = hand.last_sent
        target = np.array(hand.read().positions)
        target[ctx.joints[0]] = bad
        try:
            hand.command(JointTarget(target))
        except SafetyLimitError:
            if hand.last_sent is not before:
                _fail(f"a {bad} target raised but last_sent changed: something was sent")
            continue
        _fail(f"a target with {bad} was accepted; expected SafetyLimitError")


def check_rejects_wrong_shape(ctx: _Context) -> None:
    """A target of the wrong shape raises SafetyLimitError and nothing is sent."""
    hand, n = ctx.hand, ctx.hand.spec.n_joints
    before = hand.last_sent
    try:
        hand.command(JointTarget(np.zeros(n + 1)))
    except SafetyLimitError:
        if hand.last_sent is not before:
            _fail("a wrong-shape target raised but last_sent changed")
        return
    _fail(f"a target of shape ({n + 1},) was accepted; expected SafetyLimitError")


def check_command_returns_sent(ctx: _Context) -> None:
    """command() returns the target that went out: (n,), finite, inside the limits, = last_sent."""
    hand, spec = ctx.hand, ctx.hand.spec
    sent = hand.command(JointTarget(hand.read().positions))
    if sent.positions.shape != (spec.n_joints,) or not np.all(np.isfinite(sent.positions)):
        _fail(f"command() returned {sent.positions.shape} or non-finite positions")
    if np.any(sent.positions < spec.lower - 1e-9) or np.any(sent.positions > spec.upper + 1e-9):
        _fail("command() returned a target outside the joint limits")
    if hand.last_sent is None or not np.array_equal(hand.last_sent.positions, sent.positions):
        _fail("last_sent is not the target command() returned")


def check_clamps(ctx: _Context) -> None:
    """An out-of-range target comes back clamped to the limits and to max_step per command."""
    hand, spec = ctx.hand, ctx.hand.spec
    reference = hand.command(JointTarget(hand.read().positions)).positions
    wild = np.array(reference)
    js = list(ctx.joints)
    wild[js] = np.where(_towards_middle(ctx, reference)[js] > 0, spec.upper[js] + 1.0, spec.lower[js] - 1.0)
    sent = hand.command(JointTarget(wild)).positions
    try:
        if np.any(sent < spec.lower - 1e-9) or np.any(sent > spec.upper + 1e-9):
            _fail("an out-of-range target was sent beyond the joint limits")
        step = np.max(np.abs(sent - reference))
        if step > spec.max_step + 1e-9:
            _fail(f"a target moved {step:.4f} rad in one command; spec.max_step is {spec.max_step}")
    finally:
        hand.command(JointTarget(reference))


def check_small_move(ctx: _Context) -> None:
    """A small move on the chosen joints is followed: each closes at least half its error."""
    hand = ctx.hand
    start = np.array(hand.command(JointTarget(hand.read().positions)).positions)
    target = start + ctx.amplitude * _towards_middle(ctx, start)
    try:
        for _ in range(ctx.settle_steps):
            hand.command(JointTarget(target))
            ctx.advance()
        reached = hand.read().positions
        js = list(ctx.joints)
        error = np.abs(reached[js] - target[js])
        lagging = [hand.spec.joint_names[j] for j, e in zip(js, error) if e > 0.5 * ctx.amplitude]
        if lagging:
            _fail(f"after {ctx.settle_steps} steps {lagging} are still more than half of the "
                  f"{ctx.amplitude} rad move away (errors {np.round(error, 4).tolist()} rad)")
    finally:
        for _ in range(ctx.settle_steps):
            hand.command(JointTarget(start))
            ctx.advance()


def check_fresh_samples(ctx: _Context) -> None:
    """Samples are fresh: the timestamp advances as time passes."""
    first = ctx.hand.read().timestamp
    for _ in range(max(3, ctx.settle_steps // 10)):
        ctx.advance()
    later = ctx.hand.read()
    if not later.timestamp > first:
        _fail(f"the sample timestamp did not advance ({first} -> {later.timestamp}); is read() stale?")


def check_returned_states_never_change(ctx: _Context) -> None:
    """A returned state is read-only and stays as it was while later states arrive."""
    broken = sample_mutation(ctx.hand.read, ctx.advance)
    if broken:
        _fail(broken)


def check_joint_state(ctx: _Context) -> None:
    """Where motors and joints differ (``spec.transmission``), a state carries finite spring
    displacements inside the springs' ranges and the joint angles that follow from the motors and
    springs; elsewhere it carries neither."""
    spec, state = ctx.hand.spec, ctx.hand.read()
    t = spec.transmission
    if t is None:
        if state.spring_displacements is not None or state.joint_angles is not None:
            _fail("a hand without a transmission reported spring displacements or joint angles")
        return
    springs, joints = state.spring_displacements, state.joint_angles
    if springs is None or joints is None:
        _fail("a hand with a transmission reported no spring displacements or no joint angles")
        return
    if springs.shape != (t.n_springs,) or not np.all(np.isfinite(springs)):
        _fail(f"spring displacements are not ({t.n_springs},) finite")
    if joints.shape != (t.n_joints,):
        _fail(f"joint angles are not ({t.n_joints},)")
    reach = np.array([(s.lower, s.upper) for s in t.springs]).reshape(-1, 2)
    if np.any(springs < reach[:, 0] - ctx.position_margin) or np.any(springs > reach[:, 1] + ctx.position_margin):
        _fail("spring displacements outside the springs' ranges")
    expected = t.joint_angles(state.positions, springs)
    if not np.allclose(joints, expected, atol=1e-6):
        _fail(f"joint angles differ from motors minus springs by up to {np.max(np.abs(joints - expected)):.2e} rad")


def check_deactivate(ctx: _Context) -> None:
    """After deactivate(), command() raises NotActiveError again."""
    ctx.hand.deactivate()
    try:
        ctx.hand.command(JointTarget(ctx.hand.read().positions))
    except NotActiveError:
        return
    _fail("command() after deactivate() did not raise NotActiveError")


def _towards_middle(ctx: _Context, positions: np.ndarray) -> np.ndarray:
    """+1 / -1 per joint: the direction from ``positions`` towards the middle of the range."""
    middle = (np.asarray(ctx.hand.spec.lower) + np.asarray(ctx.hand.spec.upper)) / 2.0
    return np.where(positions <= middle, 1.0, -1.0)


# (check, the lifecycle state it needs)
CHECKS: tuple[tuple[Callable[[_Context], None], str], ...] = (
    (check_spec, "any"),
    (check_read, "connected"),
    (check_command_before_activate, "connected"),
    (check_rejects_non_finite, "active"),
    (check_rejects_wrong_shape, "active"),
    (check_command_returns_sent, "active"),
    (check_clamps, "active"),
    (check_small_move, "active"),
    (check_fresh_samples, "active"),
    (check_returned_states_never_change, "connected"),
    (check_joint_state, "connected"),
    (check_deactivate, "active"),
)


def check_hand(hand: Hand, advance: Advance | None = None, *, joints: Sequence[int] | None = None,
               amplitude: float = 0.05, settle_steps: int = 50, position_margin: float = 0.05,
               allow_motion: bool = True) -> HandReport:
    """Run every Hand check and report (never raises for a failed check; see ``raise_if_failed``).

    Args:
        hand: any Hand, closed, connected or active; it is returned to that state afterwards.
        advance: called between commands to let time pass: ``rig.tick`` on a simulated rig; on
            hardware the default sleeps 10 ms.
        joints: the joints to move (default ``spec.active_joints``, else all).
        amplitude: rad of the small move (towards the middle of each joint's range).
        settle_steps: ``advance`` calls allowed for the move to be followed.
        position_margin: rad a measured position may sit outside the limits.
        allow_motion: False runs only the checks that never activate the hand.
    """
    step = advance if advance is not None else (lambda: time.sleep(0.01))
    chosen = tuple(joints) if joints is not None else (hand.spec.active_joints or tuple(range(hand.spec.n_joints)))
    ctx = _Context(hand, step, chosen, amplitude, settle_steps, position_margin)
    initial = hand.state
    results: list[CheckResult] = []
    try:
        if initial is State.ACTIVE:
            hand.deactivate()
        hand.connect()
        results.append(CheckResult("connect", True))
    except Exception as err:
        return HandReport(hand.label, (CheckResult("connect", False, f"connect() raised {err!r}"),))
    try:
        for check, needs in CHECKS:
            if needs == "active" and not allow_motion:
                continue
            if needs == "active" and hand.state is State.CONNECTED:
                try:
                    hand.activate()
                except Exception as err:
                    results.append(CheckResult("activate", False, f"activate() raised {err!r}"))
                    break
            results.append(_run(check, ctx))
    finally:
        _restore(hand, initial)
    return HandReport(hand.label, tuple(results))


def _run(check: Callable[[_Context], None], ctx: _Context) -> CheckResult:
    name = check.__name__.removeprefix("check_")
    try:
        check(ctx)
    except AssertionError as err:
        return CheckResult(name, False, str(err))
    except Exception as err:
        return CheckResult(name, False, f"raised {err!r}")
    return CheckResult(name, True)


def _restore(hand: Hand, initial: State) -> None:
    if initial is State.CLOSED:
        hand.close()
    elif initial is State.ACTIVE and hand.state is not State.ACTIVE:
        hand.activate()
    elif initial is State.CONNECTED:
        hand.deactivate()
