"""The TWENDY-ONE scene as a :class:`~handsdk.sim.world.World`, with the hand's own vocabulary.

The world is the composed one (:mod:`handsdk.sim.world`): the table, the hand entity
``"twendy_one"`` (:mod:`~handsdk.sim.entities.twendy_one`: its own fingertips with F/T sensors,
its skin ``"skin"``), the object and the XYZ stage, from the same parts as the Allegro's.
:class:`TwendySimConfig` is that world's configuration in the TWENDY-ONE's terms (model
overrides, one noise switch, its 2 ms step), and :class:`TwendyWorld` adds the names the hand's
code reads by: motors, springs, joints, the skin. The hand is upright as the Allegro (palm
facing +x, fingers up), so the seeds' start has the index on top of the object and the thumb
below it (seed 000 Fig. 3: the fingertips on a vertical line), and the motion ends with them
side by side.
"""

from __future__ import annotations

from typing import Any, cast

import mujoco
import numpy as np
import numpy.typing as npt
from pydantic import BaseModel, ConfigDict, Field

from handsdk.hands import twendy_one as t1
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.layout import TactileLayout
from handsdk.sim.config import ObjectConfig, SensorEffects, SimConfig, TactileEffects
from handsdk.sim.entities.twendy_one import (
    DROP_HEIGHT,
    OBJECT_START,
    PALM_POS,
    SKIN_LAYOUT,
    TwendyOneHand,
    skin_patches,
)
from handsdk.sim.world import World, compose

__all__ = ["DROP_HEIGHT", "FT_FINGERS", "OBJECT_START", "PALM_POS", "SKIN", "SKIN_LAYOUT", "TwendySimConfig",
           "TwendyWorld", "build_twendy_spec", "skin_patches"]

FT_FINGERS = t1.FINGERS
SKIN = "skin"  # the hand entity's skin: the world's tactile source of that name


class TwendySimConfig(BaseModel):
    """The TWENDY-ONE world: model overrides, object, physics and sensor effects."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    seed: int = Field(0, description="seeds every random effect")
    timestep: float = Field(0.002, gt=0, le=0.005, description="s, physics step: 2 ms keeps the "
                            "skin's and the coupling's 4 ms contact time constants at two steps, as "
                            "MuJoCo needs, at half the cost of 1 ms")
    control_period: float = Field(t1.SAMPLE_PERIOD, gt=0, description="s; seed 004 samples every 10 ms")
    model: dict[str, float] = Field(default_factory=dict, description="overrides of the hand's "
                                    "numbers by name (handsdk.hands.twendy_one.FACTS)")
    object: ObjectConfig = Field(default_factory=ObjectConfig)
    noise: bool = Field(True, description="skin and F/T noise (the parameters skin_noise_counts, ft_noise_*)")
    quantise: bool = Field(True, description="skin counts in whole 8-bit steps")
    gravity_compensation: bool = True
    noslip_iterations: int = Field(3, ge=0, le=50)

    @property
    def substeps(self) -> int:
        n = round(self.control_period / self.timestep)
        if n < 1 or abs(n * self.timestep - self.control_period) > 1e-9:
            raise ConfigurationError(f"control_period {self.control_period} s is not a whole number "
                                     f"of {self.timestep} s steps")
        return n

    @classmethod
    def ideal(cls, **kwargs: Any) -> TwendySimConfig:
        return cls(noise=False, quantise=False, **kwargs)

    def sim_config(self) -> SimConfig:
        """The composed world's configuration of this scene: the hand ``"twendy_one"`` with its
        own fingertips, these overrides, and the F/T noise of its estimates."""
        params = t1.twendy_parameters(self.model)
        return SimConfig(
            hand="twendy_one", fingertips={}, hand_parameters=dict(self.model), seed=self.seed,
            timestep=self.timestep, control_period=self.control_period, object=self.object,
            noslip_iterations=self.noslip_iterations, gravity_compensation=self.gravity_compensation,
            tactile=TactileEffects(noise=self.noise, drift=False, quantise=self.quantise),
            sensors=SensorEffects(ft_noise=self.noise, ft_noise_force=params["ft_noise_force"],
                                  ft_noise_torque=params["ft_noise_torque"], encoder_quantise=False))


def build_twendy_spec(config: TwendySimConfig) -> mujoco.MjSpec:
    """The TWENDY-ONE scene as an MjSpec (not compiled)."""
    return compose(config.sim_config()).spec


class TwendyWorld(World):
    """The compiled TWENDY-ONE scene, its state and its readouts in the hand's terms.

    ``config`` is the composed world's :class:`SimConfig`; ``twendy_config`` the one given.

    >>> world = TwendyWorld(TwendySimConfig.ideal())
    >>> world.motor_positions().shape, world.joint_angles().shape, world.skin_counts().shape
    ((13,), (16,), (241, 3))
    """

    def __init__(self, config: TwendySimConfig | None = None) -> None:
        self.twendy_config = config or TwendySimConfig()
        self.params = t1.twendy_parameters(self.twendy_config.model)
        super().__init__(self.twendy_config.sim_config())
        self.twendy = cast(TwendyOneHand, self.hand)
        self.hand_spec = self.twendy.device_spec(self.params["max_step"])
        self.transmission = self.hand_spec.transmission
        self._motor_q = self._qadr
        self._spring_q = self._spring_qadr

    @property
    def layout(self) -> TactileLayout:
        """The skin's layout."""
        return self.tactile_layout(SKIN)

    def set_kinematics(self, motors: npt.ArrayLike) -> None:
        """Put the motors at ``motors`` with the springs relaxed and the coupling exact."""
        self.data.qpos[self._motor_q] = np.asarray(motors, dtype=float)
        self.data.qpos[self._spring_q] = 0.0
        self._couple_followers()

    # -- hand -------------------------------------------------------------------------------
    def motor_positions(self) -> np.ndarray:
        return self.hand_positions()

    def motor_velocities(self) -> np.ndarray:
        return self.hand_velocities()

    def motor_torques(self) -> np.ndarray:
        return self.hand_torques()

    def set_motor_targets(self, positions: npt.ArrayLike) -> None:
        self.set_hand_targets(positions)

    # -- sensors ----------------------------------------------------------------------------
    def skin_forces(self) -> np.ndarray:
        """Ideal normal force on each skin sensor, N (241,), before sensor effects."""
        return self.taxel_forces(SKIN)[:, 2]

    def skin_counts(self) -> np.ndarray:
        """(241, 3) counts as the skin reports them: pressure in the z channel, 8-bit."""
        return self.taxel_counts(SKIN)

    # -- fingertips, stage ------------------------------------------------------------------
    def touches(self, finger: str) -> bool:
        """Whether the object touches this finger's fingertip (pad or nail)."""
        body = self._tip_body[finger]
        geoms = self.data.contact.geom[:self.data.ncon]
        obj = self._object_geom
        for g1, g2 in geoms:
            other = g2 if g1 == obj else g1 if g2 == obj else -1
            if other >= 0 and self.model.geom_bodyid[other] == body:
                return True
        return False

    def define_stage_frame(self, origin: npt.ArrayLike) -> None:
        """The stage's (0, 0, 0) at a world point (the pinch centre of the start posture)."""
        self.stage_origin = np.asarray(origin, dtype=float).copy()
