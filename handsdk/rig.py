"""A rig groups one setup's devices on one backend and owns their time.

``rig.tick()`` advances one control period: on MuJoCo it steps the physics (as fast as the CPU
allows, deterministic for a seed); on hardware it waits for the next period of a real-time clock;
on replay it follows the recorded timestamps. Control code is written once::

    with Rig.from_config(seed_rig_config()) as rig:     # connects and activates every device
        obs = rig.observe()
        rig.hand.command(skill.step(obs))
        rig.tick()
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from types import TracebackType
from typing import Any, Self

from handsdk.backends import RigResources, Timebase, backend_class
from handsdk.config import RigConfig, parse_rig_config
from handsdk.interfaces import (
    ConfigurationError,
    Device,
    ForceTorque,
    Hand,
    Observation,
    Stage,
    TactileArray,
    TactileCamera,
)

logger = logging.getLogger(__name__)


class RealTimeTimebase:
    """Hardware time: ``tick`` sleeps until the next period of ``time.monotonic()``.

    A tick that starts after its deadline does not sleep and is counted in ``late_ticks``; the
    schedule then restarts from now rather than bursting to catch up.
    """

    def __init__(self) -> None:
        self._next: float | None = None
        self.late_ticks = 0

    def now(self) -> float:
        return time.monotonic()

    def tick(self, period: float) -> None:
        now = time.monotonic()
        if self._next is None:
            self._next = now
        self._next += period
        delay = self._next - now
        if delay > 0:
            time.sleep(delay)
        else:
            self.late_ticks += 1
            logger.warning("control loop running late by %.1f ms", -delay * 1e3)
            self._next = now


class Rig:
    """The devices of one setup, their shared resources and their time."""

    def __init__(
        self,
        config: RigConfig,
        devices: Mapping[tuple[str, str], Device],
        resources: RigResources,
    ) -> None:
        self.config = config
        self.resources = resources
        self._devices = dict(devices)
        self.timebase: Timebase = resources.timebase or RealTimeTimebase()
        self.period = config.control_period
        self._by_role: dict[str, dict[str, Any]] = {
            role: {name: dev for (r, name), dev in self._devices.items() if r == role}
            for role in ("tactile", "force_torque", "camera")}
        # observe() runs every control step: its devices, looked up once
        self._hand: Hand | None = self._devices.get(("hand", ""))  # type: ignore[assignment]
        self._tactile_items = tuple(self._by_role["tactile"].items())
        self._wrench_items = tuple(self._by_role["force_torque"].items())

    @classmethod
    def from_config(cls, config: RigConfig | Mapping[str, Any] | str | Path) -> Rig:
        cfg = config if isinstance(config, RigConfig) else parse_rig_config(config)
        resources = RigResources(config=cfg)
        devices: dict[tuple[str, str], Device] = {}
        for role, name, dev_cfg in cfg.devices():
            cls_ = backend_class(role, dev_cfg.backend)
            devices[(role, name)] = cls_.from_config(name or role, dev_cfg, resources)  # type: ignore[attr-defined]
        return cls(cfg, devices, resources)

    # -- devices ----------------------------------------------------------------------------
    def devices(self) -> Iterator[Device]:
        return iter(self._devices.values())

    def _named(self, role: str) -> dict[str, Any]:
        return dict(self._by_role[role])

    @property
    def hand(self) -> Hand:
        try:
            return self._devices[("hand", "")]  # type: ignore[return-value]
        except KeyError as err:
            raise ConfigurationError(f"rig {self.config.name!r} has no hand") from err

    @property
    def stage(self) -> Stage:
        try:
            return self._devices[("stage", "")]  # type: ignore[return-value]
        except KeyError as err:
            raise ConfigurationError(f"rig {self.config.name!r} has no stage") from err

    @property
    def tactile(self) -> dict[str, TactileArray]:
        return self._named("tactile")

    @property
    def force_torque(self) -> dict[str, ForceTorque]:
        return self._named("force_torque")

    @property
    def cameras(self) -> dict[str, TactileCamera]:
        return self._named("camera")

    @property
    def scene_object(self) -> dict[str, Any] | None:
        """The object in the rig's simulated world (recorded with each episode), or None when no
        device of the rig is simulated."""
        if any(cfg.backend == "mujoco" for _, _, cfg in self.config.devices()):
            return self.config.sim.object.model_dump()
        return None

    # -- time -------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.timebase.now()

    def tick(self) -> None:
        """Advance one control period."""
        self.timebase.tick(self.period)

    def observe(self) -> Observation:
        """Read the hand, every tactile array and every F/T sensor."""
        hand = self._hand if self._hand is not None else self.hand  # the latter raises
        return Observation(self.timebase.now(), hand.read(), {name: arr.read() for name, arr in self._tactile_items},
                           {name: ft.read() for name, ft in self._wrench_items})

    # -- lifecycle --------------------------------------------------------------------------
    def connect(self) -> Self:
        for dev in self.devices():
            dev.connect()
        return self

    def activate(self) -> Self:
        for dev in self.devices():
            dev.activate()
        return self

    def close(self) -> None:
        """Deactivate and close every device, in reverse order; every one is tried."""
        errors: list[BaseException] = []
        for dev in reversed(list(self.devices())):
            try:
                dev.close()
            except Exception as err:
                logger.exception("closing %s failed", dev.label)
                errors.append(err)
        if errors:
            raise errors[0]

    def __enter__(self) -> Self:
        try:
            return self.connect().activate()
        except BaseException:
            self.close()
            raise

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()
