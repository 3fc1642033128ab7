"""RollStick over the Allegro CAN driver against its emulator, the torque-driven scene as plant."""

from __future__ import annotations

import numpy as np
import pytest

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.can_loop import run_over_can
from handsdk.roll_stick.scene import RollScene
from handsdk.roll_stick.weights import read_dynamics_card, shipped_dynamics_path
from handsdk.skills.base import DoneReason
from handsdk.skills.roll_stick import RollGoal, RollStick
from handsdk.tactile.digit_contact import DigitContact


def test_the_skill_rolls_the_stick_to_the_centre_over_can() -> None:
    actions = read_dynamics_card(shipped_dynamics_path()).action_array()
    scene = RollScene("stick", drive="torque")
    first: list[float] = []

    def contact() -> DigitContact:
        reading = scene.read().contact
        first.append(reading.y)
        return reading

    skill = RollStick.pretrained(contact, mode="one-step", max_moves=5)
    reason, end, hand = run_over_can(scene, skill, actions[10], RollGoal(0.0, 0.0), y=0.003,
                                     channel="roll-stick-test")
    assert abs(first[0]) > 1.5  # it started off the centre (mm)
    assert reason is DoneReason.GOAL_REACHED and skill.error_mm(end.contact) <= 0.3
    assert hand.diagnostics.protocol_errors == 0 and hand.diagnostics.cycles > 100
    assert np.hypot(*scene.object_in_gel()) < 0.5  # the physics agrees (mm)
    scene.close()


def test_a_torque_driven_scene_is_not_placed_by_pd_targets() -> None:
    scene = RollScene("stick", drive="torque")
    with pytest.raises(ConfigurationError, match="torque-driven"):
        scene.place(np.zeros(7))
    scene.close()


def test_the_skill_closes_the_loop_through_both_drivers_and_their_emulators() -> None:
    from handsdk.roll_stick.can_loop import emulated_digit

    actions = read_dynamics_card(shipped_dynamics_path()).action_array()
    scene = RollScene("stick", drive="torque")
    with emulated_digit(scene) as (contact, lock):
        skill = RollStick.pretrained(contact, mode="one-step", max_moves=5)
        reason, _, hand = run_over_can(scene, skill, actions[10], RollGoal(0.0, 0.0), y=0.003,
                                       channel="roll-stick-digit-test", lock=lock)
    assert reason is DoneReason.GOAL_REACHED and hand.diagnostics.protocol_errors == 0
    assert np.hypot(*scene.object_in_gel()) < 0.5  # mm, the physics agrees with the Digit driver's frames
    scene.close()
