"""Start and goal postures per object, as data (``<object>.json``).

Each file holds the start posture (the grasp both tasks share, seed 002 Fig. 4), the goal posture
of each task, the pre-grasp the fingers close from, and the final contact each task should
reach on each pad (from the centred reference trial), with how they were made.

Seed 001's translate has a file of its own, ``<object>_translate.json``: the same start and
pre-grasp, and one goal at task parameter 0 (:func:`postures_name` says which file a task runs on).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from handsdk.control.interpolation import blend, interpolate
from handsdk.interfaces.errors import ConfigurationError
from handsdk.skills.base import task_parameter

TRANSLATE_SUFFIX = "_translate"


def postures_name(object_name: str, task: str | float) -> str:
    """The postures a task runs on: ``"sphere_40_translate"`` for ``"translate"``, else the
    object's own (``"sphere_40"``: the twist-push axis)."""
    return f"{object_name}{TRANSLATE_SUFFIX}" if task == "translate" else object_name


@dataclass(frozen=True)
class Postures:
    """Postures for one object. Joint arrays are (16,) rad in CAN order.

    Attributes:
        pregrasp: fingers open around the object.
        start: the grasp both tasks start from.
        goals: goal posture by task parameter (-1 twist, +1 push).
        final_contacts: by task parameter, (index (height m, angle rad), thumb (...)) the pad
            points the object should touch at the end.
        duration: s, the interpolation's length.
        grasp_force: N of taxel normal force each pad is pressed to before the stage lets go:
            the close flexes index j1 and thumb j2 on past ``start`` until it reads that much (a
            contact-guarded close, :class:`handsdk.skills.grasp.Grasp`); None: ``start`` as it is.
    """

    name: str
    pregrasp: np.ndarray
    start: np.ndarray
    goals: dict[float, np.ndarray]
    final_contacts: dict[float, np.ndarray]
    duration: float
    source: str
    grasp_force: float | None = None

    def __post_init__(self) -> None:
        if self.grasp_force is not None and not (math.isfinite(self.grasp_force) and self.grasp_force > 0):
            raise ConfigurationError(f"postures {self.name!r}: grasp_force must be a finite N > 0 or unset,"
                                     f" got {self.grasp_force}")

    @property
    def translate(self) -> bool:
        """Whether these are seed 001's translate postures (:func:`postures_name`)."""
        return self.name.endswith(TRANSLATE_SUFFIX)

    def check_task(self, task: str | float | None) -> None:
        """Raises ConfigurationError when a task does not run on these postures
        (``"translate"`` on twist-push postures or ``"twist"``/``"push"`` on translate ones, or a
        task parameter outside the goals': a twist on postures with a push goal only), which
        would otherwise run whatever motion sits nearest its task parameter."""
        if isinstance(task, str) and (task == "translate") != self.translate:
            raise ConfigurationError(
                f"task {task!r} does not run on postures {self.name!r}; load"
                f" {postures_name(self.name.removesuffix(TRANSLATE_SUFFIX), task)!r}")
        if task is None or self.translate:
            return
        # a task parameter beyond the goals would run the nearest goal's motion instead (a cube
        # has a push goal and no twist goal: it does not roll)
        tau, keys = task_parameter(task), sorted(self.goals)
        if not keys[0] - 1e-9 <= tau <= keys[-1] + 1e-9:
            raise ConfigurationError(
                f"postures {self.name!r} have goals at task parameters {keys} only, not {task!r} (a task"
                f" whose centred reference trial dropped the object was left without one)")

    def starting_at(self, start: np.ndarray) -> Postures:
        """These postures with the grasp's start where it ended (a contact-guarded close flexes
        on past the designed start); the goals stay."""
        return dataclasses.replace(self, start=np.array(start, dtype=float))

    def pressing_to(self, force: float | None) -> Postures:
        """These postures with ``grasp_force = force`` if they set none (``force`` None, or
        postures with a force of their own: unchanged). What the evaluations close with
        (:data:`handsdk.skills.grasp.GRASP_FORCE`)."""
        if force is None or self.grasp_force is not None:
            return self
        return dataclasses.replace(self, grasp_force=force)

    def goal(self, task: float) -> np.ndarray:
        return blend(self.goals, task)

    def interpolated(self, task: float, elapsed: float) -> np.ndarray:
        """(16,) the posture interpolation target ``elapsed`` s into the motion of ``task``
        (the start posture at 0, the goal from ``duration`` on)."""
        return interpolate(self.start, self.goal(task), elapsed / self.duration)

    def final_contact(self, task: float) -> np.ndarray:
        """(2, 2): index (height, angle), thumb (height, angle) expected at the end."""
        return blend({k: v.ravel() for k, v in self.final_contacts.items()}, task).reshape(2, 2)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "source": self.source, "duration_s": self.duration,
            "pregrasp": self.pregrasp.tolist(), "start": self.start.tolist(),
            "goals": {str(k): v.tolist() for k, v in self.goals.items()},
            "final_contacts": {str(k): v.tolist() for k, v in self.final_contacts.items()},
            # written only when set, so that postures without it keep their files and digests
            **({} if self.grasp_force is None else {"grasp_force_n": self.grasp_force}),
        }

    def to_json(self) -> str:
        """The JSON text of a postures file (what :func:`load_postures` reads)."""
        return json.dumps(self.to_dict(), indent=1) + "\n"

    def digest(self) -> str:
        """A short hash of :meth:`to_json`: episodes record it, so that outcomes of other
        postures are never taken for these (``handsdk eval --baseline-from``)."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    def save(self, path: str | Path) -> Path:
        """Write :meth:`to_json` to ``path`` (its folder is made); returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.to_json())
        return path

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Postures:
        return cls(
            name=data["name"], source=data.get("source", ""), duration=float(data["duration_s"]),
            pregrasp=np.array(data["pregrasp"]), start=np.array(data["start"]),
            goals={float(k): np.array(v) for k, v in data["goals"].items()},
            final_contacts={float(k): np.array(v) for k, v in data["final_contacts"].items()},
            grasp_force=None if data.get("grasp_force_n") is None else float(data["grasp_force_n"]),
        )


def is_shipped(name: str) -> bool:
    """Whether postures of this name ship in the package."""
    return resources.files(__name__).joinpath(f"{name}.json").is_file()


def load_postures(name_or_path: str = "sphere_40") -> Postures:
    """Shipped postures by name (``"sphere_40"``) or a JSON file by path."""
    path = Path(name_or_path)
    try:
        if path.suffix == ".json":
            text = path.read_text()
        else:
            text = resources.files(__name__).joinpath(f"{name_or_path}.json").read_text()
    except (FileNotFoundError, OSError) as err:
        raise ConfigurationError(f"no postures named {name_or_path!r}") from err
    return Postures.from_dict(json.loads(text))
