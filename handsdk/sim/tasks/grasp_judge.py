"""The pinch's final grasp as the seeds judge it: where the object ends on the pads, and how the
fingertips stand to each other.

Seed 002 Sec. V-A defines a task's goal as a grasp: for the push, the object at the bottom of
both fingertips *with the fingertips facing each other*; for the twist, at the side of the index
fingertip and the middle of the thumb. Seed 000 (Fig. 3) judges the fingertips' arrangement: they
change from lying on a vertical line to lying on a horizontal line. Where the contacts sit is
half of that; how the fingertips stand to each other is the other half.

:func:`measure` reads every value either half needs from the world at the end of a trial
(:class:`GraspMeasures`); a judge turns measures into a verdict, so any criterion can be applied
again to stored outcomes (:func:`verdict`):

* ``"contacts"``: held, and each pad's contact within :data:`CONTACT_TOLERANCE` of where the task
  should leave it (the centred reference trial);
* ``"full"``: that, and the fingertips arranged as in the centred reference trial's grasp: the
  pinch axis (from the thumb's contact to the index's, palm frame) within
  :data:`PINCH_AXIS_TOLERANCE`, the pads facing each other no more than
  :data:`OPPOSITION_TOLERANCE` less than there, and no index or thumb joint within
  :data:`JOINT_MARGIN` of a limit.

The reference arrangement is measured, not computed from the goal posture: at the end of the
centred reference trial the PD has yielded to the grip (6 degrees of pad opposition on the 40 mm
sphere's push), so the goal posture's kinematics would misplace it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.entities.fingertip import PAD_CENTRE, PAD_SEMI_AXES, pad_point
from handsdk.sim.tasks.outcome import Outcome
from handsdk.sim.world import World

JudgeName = Literal["contacts", "full"]
JUDGES: tuple[JudgeName, ...] = ("contacts", "full")

DROP_HEIGHT = 0.12  # m: an object whose centre falls below this was dropped
CONTACT_TOLERANCE = 0.0025  # m on the pad surface: half a taxel pitch, i.e. the object ends on
# the same taxel as in the reference trial
PINCH_AXIS_TOLERANCE = 15.0  # degrees: contacts each within 2.5 mm of the reference's tilt the
# axis across a 40 mm pinch by up to 2 * atan(2.5 / 20) = 14 degrees; more is a different
# arrangement (seed 000 Fig. 3's "horizontal line" visibly missed), not the contacts' tolerance
OPPOSITION_TOLERANCE = 15.0  # degrees, one-sided: a contact 2.5 mm around the pad's 12 mm radius
# turns its normal by 12 degrees, so a grasp within the contact tolerance may face up to that much
# less; pads turned further away from each other no longer "face each other" (seed 002 Sec. V-A)
JOINT_MARGIN = 0.02  # rad: closer than this to a limit, the joint rests on its stop (over ten
# times the encoder's 0.0015 rad step) and the controller has lost that joint's authority
ACTIVE_JOINTS = allegro.INDEX + allegro.THUMB
PADS = ("index", "thumb")
FAILURES = ("dropped", "contacts", "arrangement", "joint limit")  # in the order a verdict names them


def pad_distance(a: tuple[float, float], b: npt.NDArray[np.float64]) -> float:
    """Approximate distance on the pad surface between two (height, angle) points, m."""
    return float(np.hypot(a[0] - b[0], (a[1] - b[1]) * PAD_SEMI_AXES[1]))


@dataclass(frozen=True)
class Arrangement:
    """How the two fingertips stand to each other at their contacts.

    Attributes:
        pinch_axis: unit vector from the thumb's contact to the index's, palm frame.
        opposition: degrees between the two pads' outward normals there (180: facing each other).
    """

    pinch_axis: tuple[float, float, float]
    opposition: float


@dataclass(frozen=True)
class GraspMeasures:
    """Everything a judge reads at the end of a trial (JSON-ready through :meth:`to_dict`).

    Attributes:
        object_height: m, world z of the object's centre.
        contact_errors: m on the pad surface, index and thumb, from where the task should leave
            them (inf: that pad does not touch the object).
        joint_margins: rad, each index and thumb joint's distance to its nearer limit (links,
            ground truth), index j0-j3 then thumb j0-j3.
        arrangement: the fingertips' arrangement now (None: a pad lost the object).
        reference: the centred reference trial's arrangement (None: none was measured).
        posture_error: rad, the largest index/thumb joint error from the nominal goal.
    """

    object_height: float
    contact_errors: tuple[float, float]
    joint_margins: tuple[float, ...]
    arrangement: Arrangement | None
    reference: Arrangement | None
    posture_error: float

    @property
    def dropped(self) -> bool:
        return self.object_height < DROP_HEIGHT or not all(math.isfinite(e) for e in self.contact_errors)

    @property
    def pinch_axis_error(self) -> float | None:
        """Degrees between the pinch axis and the reference's (None: either is missing)."""
        if self.arrangement is None or self.reference is None:
            return None
        cos = float(np.dot(self.arrangement.pinch_axis, self.reference.pinch_axis))
        return math.degrees(math.acos(min(1.0, max(-1.0, cos))))

    @property
    def opposition_loss(self) -> float | None:
        """Degrees the pads face each other less than in the reference (negative: more)."""
        if self.arrangement is None or self.reference is None:
            return None
        return self.reference.opposition - self.arrangement.opposition

    def to_dict(self) -> dict[str, Any]:
        """The measures, and the derived angles beside them for reading (infinities as None)."""
        record = asdict(self)
        record["contact_errors"] = [e if math.isfinite(e) else None for e in self.contact_errors]
        record["joint_margins"] = list(self.joint_margins)
        for name in ("arrangement", "reference"):  # lists, as JSON gives them back
            if record[name] is not None:
                record[name]["pinch_axis"] = list(record[name]["pinch_axis"])
        record["pinch_axis_error"] = self.pinch_axis_error
        record["opposition_loss"] = self.opposition_loss
        record["dropped"] = self.dropped
        return record

    @classmethod
    def from_dict(cls, record: dict[str, Any]) -> GraspMeasures:
        """The measures of :meth:`to_dict` (derived values are computed again, not read).

        Raises:
            ConfigurationError: a field is missing.
        """
        try:
            return cls(
                object_height=float(record["object_height"]),
                contact_errors=tuple(math.inf if e is None else float(e)  # type: ignore[arg-type]
                                     for e in record["contact_errors"]),
                joint_margins=tuple(float(m) for m in record["joint_margins"]),
                arrangement=_arrangement(record["arrangement"]), reference=_arrangement(record["reference"]),
                posture_error=float(record["posture_error"]))
        except (KeyError, TypeError) as err:
            raise ConfigurationError(f"stored grasp measures lack {err}: {sorted(record)}") from err


def _arrangement(record: dict[str, Any] | None) -> Arrangement | None:
    if record is None:
        return None
    x, y, z = (float(v) for v in record["pinch_axis"])
    return Arrangement((x, y, z), float(record["opposition"]))


def arrangement(world: World) -> Arrangement | None:
    """The fingertips' arrangement at their pads' contacts now (None: a pad touches nothing)."""
    index, thumb = (world.contact_location(pad) for pad in PADS)
    if index is None or thumb is None:
        return None
    palm = world.model.body("palm").id
    to_palm = world.data.xmat[palm].reshape(3, 3).T
    points, normals = [], []
    for pad, (height, angle) in zip(PADS, (index, thumb)):
        origin, rotation = world.fingertip_pose(pad)
        point, normal = pad_point(height + PAD_CENTRE[2], angle)
        points.append(to_palm @ (origin + rotation @ point))
        normals.append(to_palm @ rotation @ normal)
    axis = points[0] - points[1]
    x, y, z = (float(v) for v in axis / np.linalg.norm(axis))
    opposition = math.degrees(math.acos(min(1.0, max(-1.0, float(-normals[0] @ normals[1])))))
    return Arrangement((x, y, z), 180.0 - opposition)


def joint_margins(world: World) -> tuple[float, ...]:
    """rad: each index and thumb joint's distance to its nearer limit (ground truth)."""
    q = world.link_positions()[list(ACTIVE_JOINTS)]
    lower, upper = allegro.LOWER[list(ACTIVE_JOINTS)], allegro.UPPER[list(ACTIVE_JOINTS)]
    return tuple(float(m) for m in np.minimum(q - lower, upper - q))


def measure(world: World, expected: npt.NDArray[np.float64], goal: npt.NDArray[np.float64],
            reference: Arrangement | None) -> GraspMeasures:
    """The grasp's measures now: ``expected`` (2, 2) the final contacts the task should leave
    (index, thumb (height m, angle rad)), ``goal`` (16,) rad the nominal goal posture."""
    contacts = [world.contact_location(pad) for pad in PADS]
    errors = tuple(pad_distance(c, e) if c is not None else math.inf for c, e in zip(contacts, expected))
    active = list(ACTIVE_JOINTS)
    return GraspMeasures(
        object_height=float(world.object_position()[2]), contact_errors=(errors[0], errors[1]),
        joint_margins=joint_margins(world), arrangement=arrangement(world), reference=reference,
        posture_error=float(np.max(np.abs(world.hand_positions()[active] - goal[active]))))


@dataclass(frozen=True)
class Verdict:
    """A judge's verdict: success, and else the first criterion failed (:data:`FAILURES`) and why."""

    success: bool
    failure: str | None
    reason: str


@dataclass(frozen=True)
class Tolerances:
    """The criteria's tolerances (their reasons at the constants)."""

    contact: float = CONTACT_TOLERANCE  # m
    pinch_axis: float = PINCH_AXIS_TOLERANCE  # degrees
    opposition: float = OPPOSITION_TOLERANCE  # degrees
    joint_margin: float = JOINT_MARGIN  # rad
    posture: float | None = None  # rad from the nominal goal; None: not judged


def verdict(m: GraspMeasures, judge: JudgeName = "full", tolerances: Tolerances = Tolerances()) -> Verdict:
    """Judge measures with ``judge``'s criteria.

    Raises:
        ConfigurationError: an unknown judge.
    """
    if judge not in JUDGES:
        raise ConfigurationError(f"unknown judge {judge!r}; judges: {', '.join(JUDGES)}")
    if m.dropped:
        return Verdict(False, "dropped", "dropped")
    if tolerances.posture is not None and m.posture_error > tolerances.posture:
        return Verdict(False, "arrangement", f"posture off by {m.posture_error:.2f} rad")
    if max(m.contact_errors) > tolerances.contact:
        return Verdict(False, "contacts", f"contacts off by {max(m.contact_errors) * 1e3:.1f} mm")
    if judge == "contacts":
        return Verdict(True, None, "success")
    axis, loss = m.pinch_axis_error, m.opposition_loss
    if axis is None or loss is None:
        return Verdict(False, "arrangement", "no reference arrangement to judge against")
    if axis > tolerances.pinch_axis:
        return Verdict(False, "arrangement", f"pinch axis off by {axis:.1f} deg")
    if loss > tolerances.opposition:
        return Verdict(False, "arrangement", f"pads turned {loss:.1f} deg away from each other")
    tightest = int(np.argmin(m.joint_margins))
    if m.joint_margins[tightest] < tolerances.joint_margin:
        joint = ACTIVE_JOINTS[tightest]
        return Verdict(False, "joint limit", f"{allegro.JOINT_NAMES[joint]} {m.joint_margins[tightest]:.3f} rad"
                       " from its limit")
    return Verdict(True, None, "success")


GRASP = "grasp"  # an outcome's extra: its GraspMeasures.to_dict


def measures_of(outcome: Outcome) -> GraspMeasures | None:
    """The grasp measures an outcome stored (None: one recorded before they were kept)."""
    record = outcome.extra.get(GRASP)
    return None if record is None else GraspMeasures.from_dict(record)


def rejudge(outcome: Outcome, judge: JudgeName, tolerances: Tolerances = Tolerances()) -> Outcome:
    """``outcome`` with ``judge``'s verdict on its stored measures; a trial that never started
    from a grasp stays as it was, and so does one recorded before measures were kept (by the
    contacts judge) when judged by the contacts again.

    Raises:
        ConfigurationError: the outcome stored no measures for the full judge, or an unknown judge.
    """
    measures = measures_of(outcome)
    if not outcome.grasped or (measures is None and judge == "contacts"):
        return outcome
    if measures is None:
        raise ConfigurationError(f"the outcome of {outcome.controller} at {outcome.offset} stored no grasp measures"
                                 " (recorded before they were kept): run it again to judge it")
    judged = verdict(measures, judge, tolerances)
    return dataclasses.replace(outcome, success=judged.success, reason=judged.reason)


def failure_of(outcome: Outcome, judge: JudgeName, tolerances: Tolerances = Tolerances()) -> str | None:
    """Which criterion (:data:`FAILURES`) ``judge`` fails the outcome on; None: a success, and
    ``"no grasp"`` for a trial that never started."""
    if not outcome.grasped:
        return "no grasp"
    measures = measures_of(outcome)
    if measures is None:
        raise ConfigurationError("the outcome stored no grasp measures: run it again to judge it")
    return verdict(measures, judge, tolerances).failure
