"""The Allegro right hand as the hand entity ``"allegro"`` of the composed world
(:mod:`handsdk.sim.entities.base`): the hand's own model (:mod:`handsdk.hands.allegro_model`,
written from the published kinematics) placed upright in the scene.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import TYPE_CHECKING

import mujoco

from handsdk.hands import allegro
from handsdk.hands.allegro_model import PALM_QUAT, build_hand
from handsdk.interfaces.specs import HandSpec, frozen_array
from handsdk.sim.entities.base import HandEntity
from handsdk.sim.entities.registry import HANDS

if TYPE_CHECKING:
    from handsdk.sim.config import SimConfig

PALM_POS = (0.0, 0.0, 0.20)  # m: the palm's base 20 cm above the floor


@HANDS.register("allegro")
class AllegroHand(HandEntity):
    """The right Allegro V4, upright at :data:`PALM_POS`; middle and ring parked (seed 001 Sec. III-A)."""

    model_name = "allegro_v4_right"
    root = "palm"
    joints = allegro.JOINT_NAMES
    actuators = tuple(f"{j}_act" for j in allegro.JOINT_NAMES)
    fingers = allegro.FINGERS
    tip_mounts = MappingProxyType({finger: f"{finger}_tip_mount" for finger in allegro.FINGERS})
    pinch = ("index", "thumb")
    home = frozen_array(allegro.HOME)
    bare_fingertip = "round"
    encoder_resolution = float(allegro.ENCODER_RAD_PER_COUNT)

    def __init__(self, config: SimConfig) -> None:
        self.drive = config.hand_drive

    def build(self, spec: mujoco.MjSpec) -> None:
        build_hand(spec, spec.worldbody, PALM_POS, PALM_QUAT, self.drive)

    def device_spec(self, max_step: float) -> HandSpec:
        return allegro.allegro_spec(max_step=max_step)
