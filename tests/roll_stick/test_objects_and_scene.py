"""The objects build into the scene; the stick held between the tips reads as a Digit contact."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.actions import ActionSet
from handsdk.roll_stick.data import held
from handsdk.roll_stick.scene import RollScene, build_scene
from handsdk.sim.entities.registry import OBJECTS
from handsdk.sim.entities.stick import CABLE_STIFFNESS, STICK_LENGTH, Stick


def test_the_registry_names_the_four_objects() -> None:
    assert {"stick", "long_stick", "cable", "hex_key"} <= set(OBJECTS.names())
    with pytest.raises(ConfigurationError, match="unknown object 'marble'"):
        OBJECTS.create("marble", None)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["stick", "long_stick", "cable", "hex_key"])
def test_each_object_compiles_with_the_mass_it_declares(name: str) -> None:
    spec, _, thing = build_scene(name)
    model = spec.compile()
    body = model.body("object").id
    subtree = model.body_subtreemass[body]
    assert subtree == pytest.approx(thing.mass, rel=0.05)  # type: ignore[attr-defined]


def test_the_long_stick_is_twice_the_stick_and_the_key_unbalanced() -> None:
    assert OBJECTS.create("long_stick", None).length == pytest.approx(2 * STICK_LENGTH)  # type: ignore[arg-type, attr-defined]
    spec, _, key = build_scene("hex_key")
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    body = model.body("object").id
    offset = data.subtree_com[body] - data.xpos[body]
    assert np.linalg.norm(offset) > 0.01  # the mass centre is a centimetre off the grasp
    assert key.mass > 5 * Stick().mass  # type: ignore[attr-defined]


def test_the_cable_bends_with_stiffness() -> None:
    spec, _, _ = build_scene("cable")
    model = spec.compile()
    bends = [model.joint(j) for j in range(model.njnt) if model.joint(j).name.startswith("cable_")]
    assert len(bends) == 7
    assert all(math.isclose(b.stiffness[0], CABLE_STIFFNESS) for b in bends)


def test_a_placed_stick_is_held_and_perceived_where_it_is(stick_scene: RollScene, action_set: ActionSet) -> None:
    reading = stick_scene.place(action_set.actions[0], y=0.003)
    assert held(reading)
    _, truth_y = stick_scene.object_in_gel()
    assert abs(reading.contact.y - truth_y) < 1.0  # mm: perception against the ground truth
    assert reading.hand.angles.shape == (8,) and reading.hand.torques.shape == (8,)
    assert np.any(np.abs(reading.hand.torques) > 1e-3)  # the fingers squeeze


def test_rolling_moves_the_contact(stick_scene: RollScene, action_set: ActionSet) -> None:
    stick_scene.place(action_set.actions[0])
    positions = [stick_scene.apply(a).contact.y for a in action_set.actions[::20]]
    assert np.ptp(positions) > 1.0  # mm
