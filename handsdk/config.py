"""The rig's configuration: which devices, on which backend, with what settings.

Each backend keeps its own pydantic model beside it (``Backend.Config``); this module gathers them.
Unknown keys are refused and every error names its field, e.g.
``hand.kp_scale: Input should be greater than 0``. The backend of a device is one line,
``backend: mujoco | allegro_can | replay``, never a code change.

>>> cfg = parse_rig_config({"backend": "mujoco", "hand": {}})
>>> cfg.device_config("hand").backend
'mujoco'
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, model_validator

from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.config import SimConfig

ROLES_SINGLE = ("hand", "stage")
ROLES_NAMED = ("tactile", "force_torque", "camera")


class DeviceConfig(BaseModel):
    """Base of every backend's configuration model."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    backend: str = Field(description="which backend serves this device (mujoco, replay, a driver)")


class RigConfig(BaseModel):
    """One setup's devices. Device sections are validated by their backend's own model."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field("rig", description="what the rig is called in logs and recordings")
    backend: str = Field("mujoco", description="default backend for devices that name none")
    control_period: float = Field(0.01, gt=0, description="s; the seeds' 100 Hz")
    sim: SimConfig = Field(default_factory=SimConfig, description="the MuJoCo world, if used")
    hand: dict[str, Any] | None = None
    stage: dict[str, Any] | None = None
    tactile: dict[str, dict[str, Any]] = Field(default_factory=dict)
    force_torque: dict[str, dict[str, Any]] = Field(default_factory=dict)
    camera: dict[str, dict[str, Any]] = Field(default_factory=dict)
    _parsed: dict[tuple[str, str], DeviceConfig] = PrivateAttr(default_factory=dict)

    @model_validator(mode="after")
    def _validate_devices(self) -> RigConfig:
        from handsdk.backends import backend_class

        problems: list[str] = []
        parsed: dict[tuple[str, str], DeviceConfig] = {}
        for role, name, raw in self._raw_entries():
            where = role if name == "" else f"{role}.{name}"
            data = {"backend": self.backend, **raw}
            try:
                cls = backend_class(role, data["backend"])
                parsed[(role, name)] = cls.Config.model_validate(data)  # type: ignore[attr-defined]
            except ConfigurationError as err:
                problems.append(f"{where}.backend: {err}")
            except ValidationError as err:
                for e in err.errors():
                    field = ".".join(str(p) for p in e["loc"])
                    problems.append(f"{where}.{field}: {e['msg']}")
        if problems:
            raise ValueError("; ".join(problems))
        self._parsed = parsed
        return self

    def _raw_entries(self) -> Iterator[tuple[str, str, Mapping[str, Any]]]:
        for role in ROLES_SINGLE:
            raw = getattr(self, role)
            if raw is not None:
                yield role, "", raw
        for role in ROLES_NAMED:
            for name, raw in getattr(self, role).items():
                yield role, name, raw

    def device_config(self, role: str, name: str = "") -> DeviceConfig:
        return self._parsed[(role, name)]

    def devices(self) -> list[tuple[str, str, DeviceConfig]]:
        """(role, name, config) for every device, in declaration order."""
        return [(role, name, cfg) for (role, name), cfg in self._parsed.items()]

    def find_device(self, role: str, backend: str, name: str | None = None) -> tuple[str, DeviceConfig]:
        """The (name, config) of the ``role`` device on ``backend``: the one called ``name``, or
        the only one (a hand's and a stage's name is their role).

        Raises:
            ConfigurationError: no such device, or several where no name was given.
        """
        found = [(n or r, cfg) for r, n, cfg in self.devices()
                 if r == role and cfg.backend == backend and name in (None, n or r)]
        if len(found) != 1:
            what = f"{role} device{'' if name is None else f' {name!r}'} on backend {backend!r}"
            names = ", ".join(n for n, _ in found)
            raise ConfigurationError(f"rig {self.name!r} has {len(found) or 'no'} {what}"
                                     + (f" ({names}): name one" if found else ""))
        return found[0]


def parse_rig_config(data: Mapping[str, Any] | str | Path) -> RigConfig:
    """Validate a rig configuration from a mapping or a JSON file.

    Raises:
        ConfigurationError: listing every invalid field by its dotted path.
    """
    if isinstance(data, (str, Path)):
        data = read_rig_file(data)
    try:
        return RigConfig.model_validate(data)
    except ValidationError as err:
        lines = []
        for e in err.errors():
            loc = ".".join(str(p) for p in e["loc"])
            msg = e["msg"].removeprefix("Value error, ")
            lines.append(f"{loc}: {msg}" if loc else msg)
        raise ConfigurationError("invalid rig configuration: " + "; ".join(lines)) from err


def read_rig_file(path: str | Path) -> dict[str, Any]:
    """A rig configuration file's JSON, unvalidated.

    Raises:
        ConfigurationError: the file does not read or is not a JSON object.
    """
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ConfigurationError(f"cannot read rig configuration {path}: {err}") from err
    if not isinstance(data, dict):
        raise ConfigurationError(f"rig configuration {path} is not a JSON object")
    return data


def seed_rig_config(**sim: Any) -> dict[str, Any]:
    """The seeds' setup on MuJoCo: Allegro right hand, uSkin + F/T on index and thumb, stage."""
    return {
        "name": "seed_allegro_uskin",
        "backend": "mujoco",
        "sim": sim,
        "hand": {},
        "stage": {},
        "tactile": {"index": {"fingertip": "index"}, "thumb": {"fingertip": "thumb"}},
        "force_torque": {"index": {"fingertip": "index"}, "thumb": {"fingertip": "thumb"}},
    }
