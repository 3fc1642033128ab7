"""Postures per object: an object by name (:class:`ObjectSpec`, ``sphere_40``), and the postures
each task runs on for it (:class:`PostureCache`): shipped, else designed once and cached as JSON.

Beside the design (:mod:`handsdk.skills.postures.design`), which it calls for an object with no
shipped postures: like the design it simulates, and no skill imports it; the evaluation, the
demonstrations and the commands do.
"""

from __future__ import annotations

import logging
import math
import re
import typing
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import ObjectConfig
from handsdk.skills.base import TWIST
from handsdk.skills.grasp import GRASP_FORCE
from handsdk.skills.postures import Postures, load_postures, postures_name
from handsdk.skills.postures.design import DESIGN_VERSION, design

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ObjectSpec:
    """An object by shape and size, named ``<shape>_<mm>`` like the shipped postures.

    >>> ObjectSpec.parse("cylinder_50")
    ObjectSpec(shape='cylinder', size=0.05)
    >>> ObjectSpec.parse("sphere_40").name
    'sphere_40'
    """

    shape: str
    size: float  # m

    @property
    def name(self) -> str:
        return f"{self.shape}_{round(self.size * 1000)}"

    def config(self) -> ObjectConfig:
        return ObjectConfig.model_validate({"shape": self.shape, "size": self.size})

    @classmethod
    def parse(cls, text: str) -> ObjectSpec:
        """``"sphere_40"`` or ``"sphere:40"`` (mm) -> the object; checked against ObjectConfig."""
        match = re.fullmatch(r"([a-z]+)[_:](\d+(?:\.\d+)?)", text.strip().lower())
        if match is None:
            raise ConfigurationError(f"object {text!r}: expected <shape>_<mm> or <shape>:<mm>, e.g. sphere_40")
        spec = cls(match.group(1), float(match.group(2)) / 1000)
        fields = ObjectConfig.model_fields
        shapes = typing.get_args(fields["shape"].annotation)
        low, high = (1000 * next(m.ge for m in fields["size"].metadata if hasattr(m, "ge")),
                     1000 * next(m.le for m in fields["size"].metadata if hasattr(m, "le")))
        if spec.shape not in shapes:
            raise ConfigurationError(f"object {text!r}: no shape {spec.shape!r}; known: {', '.join(shapes)}")
        if not low <= spec.size * 1000 <= high:
            raise ConfigurationError(f"object {text!r}: {spec.size * 1000:g} mm is outside {low:g}-{high:g} mm")
        try:
            spec.config()
        except ValueError as err:
            raise ConfigurationError(f"object {text!r}: {err}") from err
        return spec


class PostureCache:
    """Postures per object: the shipped ones, else a JSON file in ``folder``, else designed.

    Designing takes about a second per object (solving the pinch kinematics and running the
    centred reference trials); the file makes later evaluations reuse it. Delete it to redesign.
    """

    def __init__(self, folder: Path | None = None, files: Sequence[str | Path] = (),
                 grasp_force: float | None = GRASP_FORCE) -> None:
        """``files``: postures JSON files that serve the postures they name (their ``name``,
        e.g. ``sphere_40``) instead of the shipped or designed ones: a start grasp designed
        otherwise (``handsdk postures --start-flex``), say. ``grasp_force``: N each postures
        served presses each pad to before the stage lets go where it sets no force of its own
        (``Postures.pressing_to``; default :data:`~handsdk.skills.grasp.GRASP_FORCE`;
        None: those close to the start as solved).

        Raises:
            ConfigurationError: a file that does not load, or two files naming the same postures.
        """
        if grasp_force is not None and not (math.isfinite(grasp_force) and grasp_force > 0):
            raise ConfigurationError(f"grasp force must be a finite N > 0, got {grasp_force}")
        self.folder = folder
        self.grasp_force = grasp_force
        self._memory: dict[str, Postures] = {}
        from_file: dict[str, str | Path] = {}  # postures name -> the file that gave it
        for path in files:
            postures = self._pressing(load_postures(str(path)))
            if postures.name in from_file:
                raise ConfigurationError(
                    f"two postures files name {postures.name!r}: {from_file[postures.name]} and {path}")
            self._memory[postures.name], from_file[postures.name] = postures, path
        self._unused = set(self._memory)  # files' postures no get() has asked for yet

    def get(self, obj: ObjectSpec, task: str | float = TWIST) -> Postures:
        """The postures ``task`` (a task parameter, or ``"translate"``) runs on for ``obj``
        (:func:`postures_name`).

        Raises:
            PostureDesignError: the design's centred reference trial dropped the object.
        """
        name = postures_name(obj.name, task)
        self._unused.discard(name)
        if name not in self._memory:
            self._memory[name] = self._pressing(self._load(obj, name, translate=task == "translate"))
        return self._memory[name]

    def _pressing(self, postures: Postures) -> Postures:
        return postures.pressing_to(self.grasp_force)

    @property
    def unused(self) -> list[str]:
        """Postures that a file supplied and nothing has asked for (a file for another object)."""
        return sorted(self._unused)

    def _load(self, obj: ObjectSpec, name: str, translate: bool) -> Postures:
        try:
            return load_postures(name)
        except ConfigurationError:
            pass
        path = None if self.folder is None else self.folder / f"{name}.v{DESIGN_VERSION}.json"
        if path is not None and path.exists():
            return load_postures(str(path))

        logger.info("designing postures %s", name)
        postures = design(obj.config(), translate=translate)
        if path is not None:
            postures.save(path)
        return postures
