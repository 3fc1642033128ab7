"""One episode's outcome: the verdict a task reached and every value it measured to reach it."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

ENCODER_ERROR = "encoder_error"  # extra: the world's SensorEffects.encoder_error (rad), when set
ENCODER_OFFSETS = "encoder_offsets"  # extra: that trial's draw of it, (16,) rad, link minus reading


@dataclass(frozen=True)
class Outcome:
    """One episode's result (one record per episode).

    Attributes:
        task: the task parameter (twist -1, push +1; translate 0 on its own postures).
        offset: m, where the stage placed the object (stage frame).
        success: the task's verdict; ``reason`` says why not (or ``"success"``).
        dropped: the object fell below the drop height or a pad lost it.
        posture_reached: the joints' error from the nominal goal is within the tolerance asked
            for (always True where none was).
        contacts_reached: both pads' final contacts are within the contact tolerance.
        posture_error: rad, the largest index/thumb joint error from the nominal goal.
        contact_errors: m on the pad surface, index and thumb, from where the task should leave
            them (inf: no contact).
        final_contacts: index and thumb (height m, angle rad) of the final contact, None if none.
        steps: control steps the skill ran.
        controller: the skill's name.
        object_position: m, world, the object's centre at the end (ground truth).
        joint_positions: (16,) rad, the joints as measured at the end.
        grasped: False when the start grasp did not hold the object and the skill never ran.
    """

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
    grasped: bool = True
    # measured values beside the verdict; None in records written before they were kept
    object_position: tuple[float, float, float] | None = None
    joint_positions: tuple[float, ...] | None = None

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
        for name in ("object_position", "joint_positions"):
            if fields.get(name) is not None:
                fields[name] = tuple(fields[name])
        return cls(**fields)
