"""Outcomes as the papers define success, judged from the simulation's ground truth.

Seed 001 Sec. V-A: success = the object was not dropped and the desired grasping posture was
reached. Seed 002 Sec. V-A says what the grasping posture is: where the object ends on the
fingertips (push, at the bottom of both fingertips; twist, at the side of the index fingertip and
the middle of the thumb). We judge:

* no grasp: the fingers closed at the start posture do not hold the object at this offset, so
  the trial never starts (``grasped`` False; the protocols do not count it: no controller runs);
* dropped: the object fell (below the drop height) or is no longer touched by both pads;
* contacts reached: each pad's final contact within ``contact_tolerance`` (m on the pad surface)
  of where the task should leave it (the centred reference trial, stored with the postures).

The joint angles are not part of success: a grasp is defined by where the object sits, and a
controller that adapts to an off-centre object must end at other joint angles than the nominal
goal (the adaptive demonstrator, :mod:`handsdk.demonstrations.demonstrator`, does exactly that). The
largest index/thumb joint error from the nominal goal is still reported (``posture_error``), and
``posture_tolerance`` (rad) makes it a requirement again where a study wants one.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from handsdk.hands import allegro
from handsdk.sim.entities.fingertip import PAD_SEMI_AXES
from handsdk.sim.world import World
from handsdk.skills.postures import Postures

ENCODER_ERROR = "encoder_error"  # extra: the world's SensorEffects.encoder_error (rad), when set
ENCODER_OFFSETS = "encoder_offsets"  # extra: that trial's draw of it, (16,) rad, link minus reading

CONTACT_TOLERANCE = 0.0025  # m on the pad surface: half a taxel pitch, i.e. the object ends on
# the same taxel as in the reference trial


@dataclass(frozen=True)
class Outcome:
    """One episode's result (one record per episode)."""

    task: float
    offset: tuple[float, float, float]
    success: bool
    dropped: bool
    posture_reached: bool
    contacts_reached: bool
    posture_error: float
    contact_errors: tuple[float, float]
    final_contacts: tuple[tuple[float, float] | None, tuple[float, float] | None]
    steps: int
    controller: str
    reason: str = ""
    extra: dict[str, Any] = field(default_factory=dict)
    grasped: bool = True  # False: the start grasp did not hold the object, the skill never ran

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @classmethod
    def from_record(cls, record: dict[str, Any]) -> Outcome:
        """The outcome of one ``outcomes.jsonl`` line (``handsdk eval --out``), where an
        infinite contact error (no contact) was written as null."""
        fields = dict(record)
        fields["offset"] = tuple(record["offset"])
        fields["contact_errors"] = tuple(float("inf") if e is None else e for e in record["contact_errors"])
        fields["final_contacts"] = tuple(None if c is None else tuple(c) for c in record["final_contacts"])
        return cls(**fields)


def pad_distance(a: tuple[float, float], b: np.ndarray) -> float:
    """Approximate distance on the pad surface between two (height, angle) points, m."""
    return float(np.hypot(a[0] - b[0], (a[1] - b[1]) * PAD_SEMI_AXES[1]))


def judge(world: World, postures: Postures, task: float, offset: npt.ArrayLike, steps: int, controller: str,
          posture_tolerance: float | None = None,
          contact_tolerance: float = CONTACT_TOLERANCE) -> Outcome:
    goal = postures.goal(task)
    active = np.array(allegro.INDEX + allegro.THUMB)
    posture_error = float(np.max(np.abs(world.hand_positions()[active] - goal[active])))
    contacts = (world.contact_location("index"), world.contact_location("thumb"))
    expected = postures.final_contact(task)
    dropped = world.is_dropped() or contacts[0] is None or contacts[1] is None
    errors = tuple(pad_distance(c, e) if c is not None else float("inf") for c, e in zip(contacts, expected))
    posture_ok = posture_tolerance is None or posture_error <= posture_tolerance
    contacts_ok = all(e <= contact_tolerance for e in errors)
    success = not dropped and posture_ok and contacts_ok
    if dropped:
        reason = "dropped"
    elif not posture_ok:
        reason = f"posture off by {posture_error:.2f} rad"
    elif not contacts_ok:
        reason = f"contacts off by {max(errors) * 1e3:.1f} mm"
    else:
        reason = "success"
    ox, oy, oz = (float(v) for v in np.asarray(offset, dtype=float))
    return Outcome(task=task, offset=(ox, oy, oz), success=success, dropped=dropped,
                   posture_reached=posture_ok, contacts_reached=contacts_ok, posture_error=posture_error,
                   contact_errors=(errors[0], errors[1]), final_contacts=contacts, steps=steps,
                   controller=controller, reason=reason, extra=world_extra(world))


def world_extra(world: World) -> dict[str, Any]:
    """What an outcome records of its world beyond the defaults: the joints' hidden error."""
    error = world.config.sensors.encoder_error
    return {ENCODER_ERROR: error, ENCODER_OFFSETS: world.encoder_offsets.tolist()} if error else {}
