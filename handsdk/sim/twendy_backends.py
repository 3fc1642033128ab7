"""The ``twendy_mujoco`` backends: the standard MuJoCo backends over a :class:`TwendyWorld`.

The standard ``hand|tactile|force_torque|stage.mujoco`` backends serve the TWENDY-ONE of a rig
whose ``sim`` section names it (``{"hand": "twendy_one", "fingertips": {}}``; the skin is the
tactile source ``"skin"``). These aliases keep the hand's own configuration: the world comes from
the hand's ``sim`` section (a :class:`TwendySimConfig`: model overrides, one noise switch, the
2 ms step), and it is a :class:`TwendyWorld`, whose motor, spring and skin readouts the TWENDY-ONE's
skills use. It is the rig's one world (the standard backends' key), its clock and timebase::

    {"backend": "twendy_mujoco", "control_period": 0.01,
     "hand": {"sim": {"model": {"dip_stiffness": 2.0}}}, "tactile": {"skin": {}},
     "force_torque": {"index": {"fingertip": "index"}}, "stage": {}}
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from handsdk.backends import RigResources
from handsdk.config import DeviceConfig
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.backends import (
    WORLD_KEY,
    MujocoForceTorque,
    MujocoHand,
    MujocoStage,
    MujocoStageConfig,
    MujocoTactileArray,
)
from handsdk.sim.twendy_world import SKIN, TwendySimConfig, TwendyWorld


def twendy_world(resources: RigResources) -> TwendyWorld:
    """The rig's TWENDY-ONE world, created on first use from the hand's ``sim`` section."""

    def create() -> TwendyWorld:
        sim = TwendySimConfig()
        try:
            hand = resources.config.device_config("hand")
        except (AttributeError, KeyError):
            hand = None
        if isinstance(hand, TwendyHandConfig):
            sim = hand.sim
        world = TwendyWorld(sim)
        resources.clock = world
        resources.timebase = world
        return world

    world = resources.get_or_create(WORLD_KEY, create)
    if not isinstance(world, TwendyWorld):
        raise ConfigurationError("a twendy_mujoco device joined a rig whose MuJoCo world is not the TWENDY-ONE's: "
                                 "use backend twendy_mujoco for all its simulated devices, or mujoco with "
                                 "sim.hand twendy_one")
    return world


class TwendyHandConfig(DeviceConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"
    sim: TwendySimConfig = Field(default_factory=TwendySimConfig, description="the TWENDY-ONE world")


class TwendyMujocoHand(MujocoHand):
    """The simulated TWENDY-ONE: 13 motor targets in; motors, springs and 16 joints out."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendyHandConfig  # type: ignore[assignment]
    world: TwendyWorld

    def __init__(self, name: str, world: TwendyWorld) -> None:
        super().__init__(name, world, max_step=world.params["max_step"])

    @classmethod
    def from_config(cls, name: str, config: TwendyHandConfig,  # type: ignore[override]
                    resources: RigResources) -> TwendyMujocoHand:
        return cls(name, twendy_world(resources))


class TwendySkinConfig(DeviceConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"


class TwendyMujocoSkin(MujocoTactileArray):
    """The 241 skin sensors (pressure in the z channel, 8-bit counts), from MuJoCo touch sensors."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendySkinConfig  # type: ignore[assignment]
    world: TwendyWorld

    def __init__(self, name: str, world: TwendyWorld) -> None:
        super().__init__(name, world, SKIN)

    @classmethod
    def from_config(cls, name: str, config: TwendySkinConfig,  # type: ignore[override]
                    resources: RigResources) -> TwendyMujocoSkin:
        return cls(name, twendy_world(resources))


class TwendyFingertipConfig(DeviceConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"
    fingertip: Literal["index", "middle", "little", "thumb"] = Field(description="which fingertip")


class TwendyMujocoForceTorque(MujocoForceTorque):
    """The 6-axis F/T sensor in a TWENDY-ONE fingertip (fingertip frame)."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendyFingertipConfig  # type: ignore[assignment]
    world: TwendyWorld

    @classmethod
    def from_config(cls, name: str, config: TwendyFingertipConfig,  # type: ignore[override]
                    resources: RigResources) -> TwendyMujocoForceTorque:
        return cls(name, twendy_world(resources), config.fingertip)


class TwendyStageConfig(MujocoStageConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"  # type: ignore[assignment]


class TwendyMujocoStage(MujocoStage):
    """The XYZ stage of the TWENDY-ONE world (seed 000 Fig. 2)."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendyStageConfig

    @classmethod
    def from_config(cls, name: str, config: MujocoStageConfig, resources: RigResources) -> TwendyMujocoStage:
        return cls(name, twendy_world(resources), config.travel, config.resolution, config.max_speed)


def twendy_rig_config(**sim: Any) -> dict[str, Any]:
    """Seed 000's set-up on MuJoCo: the hand, its skin, F/T in index and thumb, the stage."""
    return {
        "name": "seed000_twendy_one",
        "backend": "twendy_mujoco",
        "control_period": 0.01,
        "hand": {"sim": sim},
        "stage": {},
        "tactile": {"skin": {}},
        "force_torque": {"index": {"fingertip": "index"}, "thumb": {"fingertip": "thumb"}},
    }


def twendy_one_mujoco_rig_config(**sim: Any) -> dict[str, Any]:
    """The same set-up on the standard ``mujoco`` backends: ``sim`` is a :class:`SimConfig`'s
    fields over the TWENDY-ONE's defaults (``TwendySimConfig().sim_config()``)."""
    base = TwendySimConfig().sim_config().model_dump(mode="json")
    return {
        "name": "seed000_twendy_one",
        "backend": "mujoco",
        "control_period": 0.01,
        "sim": {**base, **sim},
        "hand": {},
        "stage": {},
        "tactile": {SKIN: {"fingertip": SKIN}},
        "force_torque": {"index": {"fingertip": "index"}, "thumb": {"fingertip": "thumb"}},
    }
