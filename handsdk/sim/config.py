"""Configuration of the MuJoCo world (pydantic; imports no MuJoCo, so configs load anywhere)."""

from __future__ import annotations

import json
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from handsdk.interfaces.errors import ConfigurationError


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ObjectConfig(_Strict):
    """The grasped object. Seed 001 Fig. 5: Styrofoam sphere and cylinder, 40 mm, a few grams."""

    shape: Literal["sphere", "cylinder", "egg", "cube"] = "sphere"
    size: float = Field(0.040, ge=0.020, le=0.060, description="m; diameter (sphere, cylinder), "
                        "short diameter (egg), edge (cube)")
    mass: float = Field(0.004, gt=0, le=0.2, description="kg; light foam, seed 001 Table IV: 4-11 g")
    friction: float = Field(1.0, gt=0, description="sliding friction against the skin")


class TactileEffects(_Strict):
    """How simulated taxels depart from ideal; each switchable (all off gives exact forces)."""

    noise: bool = True
    noise_counts: float = Field(12.0, ge=0, description="std of white noise, counts")
    drift: bool = True
    drift_counts_per_s: float = Field(3.0, ge=0, description="std of the random-walk drift rate")
    quantise: bool = True
    saturate: bool = True


MAX_ENCODER_ERROR = 0.1  # rad: the largest SensorEffects.encoder_error accepted


class SensorEffects(_Strict):
    """F/T and encoder imperfections."""

    ft_noise: bool = True
    ft_noise_force: float = Field(0.005, ge=0, description="N, std")
    ft_noise_torque: float = Field(0.0001, ge=0, description="N*m, std")
    encoder_quantise: bool = True
    encoder_error: float = Field(
        0.0, ge=0, le=MAX_ENCODER_ERROR, description="rad; 0 (the default) is off. Each placement of the object "
        "draws, per joint, a fixed error uniform within +-this between the link and its encoder: "
        "where in its gears' play a low-cost hand's joint sits (seed 001 Sec. VI: backlash). "
        "The PD servos the reading, so the link misses its target by as much, unseen")


SEED_FINGERTIPS = {"index": "uskin", "thumb": "uskin"}  # seed 001 Sec. III-A: two uSkin fingertips


class SimConfig(_Strict):
    """The MuJoCo world: hand, fingertips, object, stage, physics and sensor effects.

    ``hand`` and the values of ``fingertips`` are names in :mod:`handsdk.sim.entities.registry`
    (checked when the world is built, so this module needs no MuJoCo).
    """

    hand: str = Field("allegro", description="the hand entity")
    hand_parameters: dict[str, float] = Field(
        default_factory=dict, description="overrides of the hand entity's numbers by name (the "
        "TWENDY-ONE's: handsdk.hands.twendy_one.FACTS); a hand that names none refuses any")
    fingertips: dict[str, str] = Field(
        default_factory=lambda: dict(SEED_FINGERTIPS),
        description="finger -> fingertip module; the fingers left out get the hand's bare tip")
    seed: int = Field(0, description="seeds every random effect; same seed, same run")
    timestep: float = Field(0.001, gt=0, le=0.005, description="s, physics step")
    control_period: float = Field(0.01, gt=0, description="s, one rig tick (seeds: 100 Hz)")
    hand_drive: Literal["pd", "torque"] = Field(
        "pd", description="pd: the published PD law runs in the model at every physics step; "
        "torque: joints take torques from outside (the CAN emulator runs the driver's PD)")
    noslip_iterations: int = Field(5, ge=0, le=50, description="MuJoCo's no-slip solver passes: "
                                   "without them soft friction lets a pinched object creep out "
                                   "(2 mm in 10 s); 5 makes it negligible for ~10% more time")
    gravity_compensation: bool = Field(True, description="cancel link weights, as BHand's "
                                       "GRAVITY_COMP mode does on the real hand")
    object: ObjectConfig = Field(default_factory=ObjectConfig)
    tactile: TactileEffects = Field(default_factory=TactileEffects)
    sensors: SensorEffects = Field(default_factory=SensorEffects)
    tactile_layout: str = Field("seed_fingertip_24", description="taxel layout of the uSkin fingertips")

    @model_validator(mode="after")
    def _period_is_whole_steps(self) -> SimConfig:
        ratio = self.control_period / self.timestep
        if abs(ratio - round(ratio)) > 1e-6:
            raise ConfigurationError(
                f"control_period {self.control_period} s is not a whole number of physics "
                f"timesteps ({self.timestep} s)"
            )
        return self

    def __hash__(self) -> int:  # frozen, so hashable; the fingertips dict is not, its sorted JSON is
        return hash(json.dumps(self.model_dump(mode="json"), sort_keys=True))

    @property
    def substeps(self) -> int:
        return round(self.control_period / self.timestep)

    @classmethod
    def ideal(cls, **kwargs: Any) -> SimConfig:
        """No noise, drift, quantisation or saturation: exact readings for tests."""
        off = {"noise": False, "drift": False, "quantise": False, "saturate": False}
        return cls.model_validate({"tactile": off, "sensors": {"ft_noise": False, "encoder_quantise": False},
                                   **kwargs})
