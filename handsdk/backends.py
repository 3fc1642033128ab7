"""The backend registry: ``"<role>.<backend>"`` -> ``"module:Class"``, imported lazily.

Built-in backends and third-party ones join the same way, through the ``handsdk.backends`` entry
point group (see ``pyproject.toml``), the way python-can's interfaces do. A missing vendor library
breaks only its own backend, when it is first used, with an error naming the backend and the
failed import.

Each backend class carries its pydantic configuration model as ``Config`` and builds itself with
``from_config(name, config, resources)``; ``resources`` holds what devices of one rig share (the
MuJoCo world, the replayed episode, the rig's clock).
"""

from __future__ import annotations

import importlib
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from importlib.metadata import entry_points
from typing import Any, Protocol, TypeVar

from handsdk.interfaces.device import Clock, Device, MonotonicClock
from handsdk.interfaces.errors import ConfigurationError

logger = logging.getLogger(__name__)

ENTRY_POINT_GROUP = "handsdk.backends"

# The built-ins, so the registry works from a source checkout that was never pip-installed. A
# backend's key is its folder's name (drivers/<backend>/; sim/ serves mujoco, replay/ replay).
BUILTIN: dict[str, str] = {
    "hand.mujoco": "handsdk.sim.backends:MujocoHand",
    "tactile.mujoco": "handsdk.sim.backends:MujocoTactileArray",
    "force_torque.mujoco": "handsdk.sim.backends:MujocoForceTorque",
    "stage.mujoco": "handsdk.sim.backends:MujocoStage",
    "tactile.uskin_serial": "handsdk.drivers.uskin_serial.driver:UskinSerialTactileArray",
    "tactile.xela_ws": "handsdk.drivers.xela_ws.driver:XelaWsTactileArray",
    "stage.xyz_stage": "handsdk.drivers.xyz_stage.driver:XyzSerialStage",
    "hand.replay": "handsdk.replay.backends:ReplayHand",
    "tactile.replay": "handsdk.replay.backends:ReplayTactileArray",
    "force_torque.replay": "handsdk.replay.backends:ReplayForceTorque",
    "stage.replay": "handsdk.replay.backends:ReplayStage",
    "camera.replay": "handsdk.replay.backends:ReplayTactileCamera",
    "camera.video": "handsdk.replay.video:VideoTactileCamera",
    "camera.mujoco": "handsdk.sim.camera_backend:MujocoTactileCamera",
    "camera.digit": "handsdk.drivers.digit:DigitCamera",
    "hand.allegro_can": "handsdk.drivers.allegro_can:AllegroCanHand",
    "hand.twendy_mujoco": "handsdk.sim.twendy_backends:TwendyMujocoHand",
    "tactile.twendy_mujoco": "handsdk.sim.twendy_backends:TwendyMujocoSkin",
    "force_torque.twendy_mujoco": "handsdk.sim.twendy_backends:TwendyMujocoForceTorque",
    "stage.twendy_mujoco": "handsdk.sim.twendy_backends:TwendyMujocoStage",
    "hand.twendy_bridge": "handsdk.drivers.twendy_bridge:TwendyBridgeHand",
    "tactile.twendy_bridge": "handsdk.drivers.twendy_bridge:TwendyBridgeSkin",
    "force_torque.twendy_bridge": "handsdk.drivers.twendy_bridge:TwendyBridgeForceTorque",
}


class Timebase(Protocol):
    """Owns a rig's time: ``tick(period)`` advances one control period."""

    def now(self) -> float: ...

    def tick(self, period: float) -> None: ...


T = TypeVar("T")


@dataclass
class RigResources:
    """What the devices of one rig share. Backends put shared objects here by key."""

    config: Any
    clock: Clock = field(default_factory=MonotonicClock)
    timebase: Timebase | None = None
    shared: dict[str, Any] = field(default_factory=dict)

    def get_or_create(self, key: str, factory: Callable[[], T]) -> T:
        if key not in self.shared:
            self.shared[key] = factory()
        return self.shared[key]  # type: ignore[no-any-return]


@lru_cache(maxsize=1)
def _entry_point_table() -> dict[str, str]:
    table: dict[str, str] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        table[ep.name] = ep.value
    return table


def registered() -> dict[str, str]:
    """Every known backend key -> ``module:Class``."""
    return {**BUILTIN, **_entry_point_table()}


def available(role: str | None = None) -> list[str]:
    """Backend names for a role (``"hand"`` -> ``["allegro_can", "mujoco", ...]``), or all keys."""
    keys = sorted(registered())
    if role is None:
        return keys
    return [k.split(".", 1)[1] for k in keys if k.split(".", 1)[0] == role]


def backend_class(role: str, backend: str) -> type[Device]:
    """Import and return the class registered as ``role.backend``.

    Raises:
        ConfigurationError: nothing registered under that name, or its import failed.
    """
    key = f"{role}.{backend}"
    target = registered().get(key)
    if target is None:
        known = ", ".join(available(role)) or "none"
        raise ConfigurationError(f"no {role} backend named {backend!r}; known: {known}")
    module_name, _, attr = target.partition(":")
    try:
        module = importlib.import_module(module_name)
        cls = getattr(module, attr)
    except (ImportError, AttributeError) as err:
        raise ConfigurationError(
            f"backend {key!r} ({target}) could not be imported: {err}. "
            f"Is the package that provides it installed?"
        ) from err
    return cls  # type: ignore[no-any-return]


def build_device(role: str, name: str, config: Any, rig_config: Any = None,
                 resources: RigResources | None = None) -> Device:
    """A device of the backend its configuration names (``config``: the backend's ``Config``,
    as :class:`~handsdk.config.RigConfig` validated it), built as a rig builds it, with
    ``resources`` (default: fresh ones of its own).

    Raises:
        ConfigurationError: the backend is not registered or does not import.
    """
    cls = backend_class(role, config.backend)
    resources = resources if resources is not None else RigResources(config=rig_config)
    return cls.from_config(name, config, resources)  # type: ignore[attr-defined,no-any-return]
