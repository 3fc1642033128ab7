"""Sim backends of the TWENDY-ONE hand, its skin, its fingertip F/T sensors and the stage.

All devices of a rig share one :class:`~handsdk.sim.twendy_world.TwendyWorld`, created by the
first of them from the hand's ``sim`` section (model overrides, object, effects) and made the
rig's clock and timebase, so ``rig.tick()`` steps the physics by one control period::

    {"backend": "twendy_mujoco", "control_period": 0.01,
     "hand": {"sim": {"model": {"dip_stiffness": 2.0}}}, "tactile": {"skin": {}},
     "force_torque": {"index": {"fingertip": "index"}}, "stage": {}}
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from handsdk.backends import RigResources
from handsdk.config import DeviceConfig
from handsdk.interfaces import ForceTorque, Hand, HandState, JointTarget, RawTactile, TactileArray, Wrench
from handsdk.sim.backends import MujocoStage, MujocoStageConfig
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld

WORLD_KEY = "mujoco.twendy_world"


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

    return resources.get_or_create(WORLD_KEY, create)


class TwendyHandConfig(DeviceConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"
    sim: TwendySimConfig = Field(default_factory=TwendySimConfig, description="the TWENDY-ONE world")


class TwendyMujocoHand(Hand):
    """The simulated TWENDY-ONE: 13 motor targets in; motors, springs and 16 joints out."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendyHandConfig

    def __init__(self, name: str, world: TwendyWorld) -> None:
        super().__init__(name, world.hand_spec, clock=world)
        self.world = world

    @classmethod
    def from_config(cls, name: str, config: TwendyHandConfig, resources: RigResources) -> TwendyMujocoHand:
        return cls(name, twendy_world(resources))

    def _read(self) -> HandState:
        w = self.world
        return HandState(w.time, self.name, w.motor_positions(), w.motor_velocities(), w.motor_torques(),
                         spring_displacements=w.spring_displacements(), joint_angles=w.joint_angles())

    def _send(self, target: JointTarget) -> JointTarget:
        self.world.set_motor_targets(target.positions)
        return target

    def _deactivate(self) -> None:
        self.world.set_motor_targets(self.world.motor_positions())


class TwendySkinConfig(DeviceConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"


class TwendyMujocoSkin(TactileArray):
    """The 241 skin sensors (pressure in the z channel, 8-bit counts), from MuJoCo touch sensors."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendySkinConfig

    def __init__(self, name: str, world: TwendyWorld) -> None:
        super().__init__(name, world.layout, clock=world)
        self.world = world

    @classmethod
    def from_config(cls, name: str, config: TwendySkinConfig, resources: RigResources) -> TwendyMujocoSkin:
        return cls(name, twendy_world(resources))

    def _read(self) -> RawTactile:
        return RawTactile(self.world.time, self.world.skin_counts())

    def _wait_next(self) -> None:
        self.world.step_control()


class TwendyFingertipConfig(DeviceConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"
    fingertip: Literal["index", "middle", "little", "thumb"] = Field(description="which fingertip")


class TwendyMujocoForceTorque(ForceTorque):
    """The 6-axis F/T sensor in a TWENDY-ONE fingertip (fingertip frame)."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendyFingertipConfig

    def __init__(self, name: str, world: TwendyWorld, fingertip: str) -> None:
        super().__init__(name, clock=world)
        self.world = world
        self.fingertip = fingertip

    @classmethod
    def from_config(cls, name: str, config: TwendyFingertipConfig,
                    resources: RigResources) -> TwendyMujocoForceTorque:
        return cls(name, twendy_world(resources), config.fingertip)

    def _read(self) -> Wrench:
        force, torque = self.world.wrench(self.fingertip)
        return Wrench(self.world.time, self.name, force, torque, frame=f"{self.fingertip}_ft")


class TwendyStageConfig(MujocoStageConfig):
    backend: Literal["twendy_mujoco"] = "twendy_mujoco"  # type: ignore[assignment]


class TwendyMujocoStage(MujocoStage):
    """The XYZ stage of the TWENDY-ONE world (seed 000 Fig. 2): the Allegro world's stage device
    over this world, which offers the same stage readouts."""

    backend: ClassVar[str] = "twendy_mujoco"
    Config = TwendyStageConfig

    @classmethod
    def from_config(cls, name: str, config: MujocoStageConfig, resources: RigResources) -> TwendyMujocoStage:
        world: Any = twendy_world(resources)  # the stage readouts MujocoStage uses
        return cls(name, world, config.travel, config.resolution, config.max_speed)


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
