"""Sim backends of Hand, TactileArray, ForceTorque and Stage over one shared :class:`World`.

Each reads only through the world's readouts. The first MuJoCo device of a rig creates the
world from ``RigConfig.sim`` and makes it the rig's clock and timebase, so ``rig.tick()`` steps
the physics by one control period.
"""

from __future__ import annotations

from typing import ClassVar, Literal

import numpy as np
from pydantic import Field

from handsdk.backends import RigResources
from handsdk.config import DeviceConfig
from handsdk.interfaces import (
    ConfigurationError,
    ForceTorque,
    Hand,
    HandState,
    JointTarget,
    RawTactile,
    Stage,
    StageSpec,
    StageState,
    TactileArray,
    Wrench,
)
from handsdk.interfaces.specs import frozen_array
from handsdk.sim.world import World

WORLD_KEY = "mujoco.world"


def _sealed(array: np.ndarray) -> np.ndarray:
    """``array``, made read-only: a sample takes a read-only array as it is (no copy)."""
    array.setflags(write=False)
    return array


def shared_world(resources: RigResources) -> World:
    """The rig's one world, created on first use and made the rig's clock and timebase."""

    def create() -> World:
        world = World(resources.config.sim)
        resources.clock = world
        resources.timebase = world
        return world

    return resources.get_or_create(WORLD_KEY, create)


class MujocoHandConfig(DeviceConfig):
    backend: Literal["mujoco"] = "mujoco"
    max_step: float = Field(0.05, gt=0, le=0.5, description="rad per control cycle the safety "
                            "layer lets a target move (0.05 rad / 10 ms = 5 rad/s)")


class MujocoHand(Hand):
    """The world's hand (``SimConfig.hand``); targets go to the PD law running inside the physics.
    A hand with series springs reports their displacements and its joints besides its motors."""

    backend: ClassVar[str] = "mujoco"
    Config = MujocoHandConfig

    def __init__(self, name: str, world: World, max_step: float = 0.05) -> None:
        if world.config.hand_drive != "pd":
            raise ConfigurationError("sim.hand_drive must be 'pd' for the mujoco hand backend "
                                     "('torque' is for the CAN emulator)")
        super().__init__(name, world.hand.device_spec(max_step), clock=world)
        self.world = world
        self._sprung = bool(world.hand.spring_joints)

    @classmethod
    def from_config(cls, name: str, config: MujocoHandConfig, resources: RigResources) -> MujocoHand:
        return cls(name, shared_world(resources), max_step=config.max_step)

    def _read(self) -> HandState:
        w = self.world
        # fresh arrays, sealed so that the state keeps them rather than copies
        if self._sprung:
            return HandState(w.time, self.name, _sealed(w.hand_positions()), _sealed(w.hand_velocities()),
                             _sealed(w.hand_torques()), spring_displacements=_sealed(w.spring_displacements()),
                             joint_angles=_sealed(w.joint_angles()))
        return HandState(w.time, self.name, _sealed(w.hand_positions()), _sealed(w.hand_velocities()),
                         _sealed(w.hand_torques()))

    def _send(self, target: JointTarget) -> JointTarget:
        self.world.set_hand_targets(target.positions)
        return target

    def _deactivate(self) -> None:
        # Hold the measured posture: the sim's "servo off" must not let a held object fall
        # through a PD target left from the last command.
        self.world.set_hand_targets(self.world.hand_positions())


class _FingertipConfig(DeviceConfig):
    backend: Literal["mujoco"] = "mujoco"
    fingertip: str = Field(description="which simulated fingertip: a finger of the world's hand "
                           "whose fingertip has the sensor (the seeds': index, thumb), or for "
                           "tactile a skin the hand declares (the TWENDY-ONE's: skin)")


class MujocoTactileArray(TactileArray):
    """A tactile source of the world: a fingertip module's taxels (the uSkin's: raw counts with
    noise, drift, quantisation, saturation) or a skin of the hand's touch sensors."""

    backend: ClassVar[str] = "mujoco"
    Config = _FingertipConfig

    def __init__(self, name: str, world: World, fingertip: str) -> None:
        super().__init__(name, world.tactile_layout(fingertip), clock=world)
        self.world = world
        self.fingertip = fingertip
        self._counts = world.counts_reader(fingertip)

    @classmethod
    def from_config(cls, name: str, config: _FingertipConfig, resources: RigResources) -> MujocoTactileArray:
        return cls(name, shared_world(resources), config.fingertip)

    def _read(self) -> RawTactile:
        return RawTactile(self.world.time, self._counts())  # the frame copies the counts

    def _wait_next(self) -> None:
        self.world.step_control()


class MujocoForceTorque(ForceTorque):
    """The 6-axis F/T sensor inside a simulated fingertip (fingertip frame)."""

    backend: ClassVar[str] = "mujoco"
    Config = _FingertipConfig

    def __init__(self, name: str, world: World, fingertip: str) -> None:
        self._reading = world.wrench_reader(fingertip)  # ConfigurationError if that fingertip has none
        super().__init__(name, clock=world)
        self.world = world
        self.fingertip = fingertip
        self._frame = f"{fingertip}_ft"

    @classmethod
    def from_config(cls, name: str, config: _FingertipConfig, resources: RigResources) -> MujocoForceTorque:
        return cls(name, shared_world(resources), config.fingertip)

    def _read(self) -> Wrench:
        reading = self._reading()  # the wrench copies its force and torque
        return Wrench(self.world.time, self.name, reading[:3], reading[3:], self._frame)


class MujocoStageConfig(DeviceConfig):
    backend: Literal["mujoco"] = "mujoco"
    travel: float = Field(0.02, gt=0, le=0.05, description="m, soft limit each way on each axis")
    resolution: float = Field(1e-4, gt=0, description="m; seed 002: steps of 0.1 mm")
    max_speed: float = Field(0.02, gt=0, description="m/s")


class MujocoStage(Stage):
    """The XYZ stage of the world, in its own frame (origin: between the fingertip centres).

    Beyond the Stage interface it can ``release()`` the object once the fingers hold it, and
    ``grip()`` it again; the seeds' stage lowers its holder away instead.
    """

    backend: ClassVar[str] = "mujoco"
    Config = MujocoStageConfig

    def __init__(self, name: str, world: World, travel: float = 0.02, resolution: float = 1e-4,
                 max_speed: float = 0.02) -> None:
        spec = StageSpec(frozen_array([-travel] * 3), frozen_array([travel] * 3), resolution, max_speed)
        super().__init__(name, spec, clock=world)
        self.world = world
        world.stage_speed = max_speed
        self._homed = False

    @classmethod
    def from_config(cls, name: str, config: MujocoStageConfig, resources: RigResources) -> MujocoStage:
        return cls(name, shared_world(resources), config.travel, config.resolution, config.max_speed)

    def _state_now(self) -> StageState:
        w = self.world
        return StageState(w.time, self.name, w.world_to_stage(w.stage_holder_position()),
                          not w.stage_moving, self._homed)

    def _home(self) -> None:
        self.world.move_stage(np.zeros(3))
        self._homed = True

    def _move_to(self, position: np.ndarray) -> None:
        self.world.move_stage(position)

    def _stop(self) -> None:
        """Hold the holder where it is: a move to its own position, done at the next step."""
        self.world.move_stage(self.world.world_to_stage(self.world.stage_holder_position()))

    def _wait(self, seconds: float) -> None:
        self.world.step_control()

    def release(self) -> None:
        """Let go of the object and lower the holder away from it."""
        self._require_active()
        self.world.release_object()

    def grip(self) -> None:
        self._require_active()
        self.world.set_stage_holding(True)


