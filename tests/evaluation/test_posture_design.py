"""Designed postures: which objects the seeds' rolling motions can carry, and the command's errors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from handsdk.cli import main
from handsdk.config import seed_rig_config
from handsdk.evaluation.episode import run_episode, world_of
from handsdk.rig import Rig
from handsdk.skills.base import TWIST
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures


def roll_axis(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Unit axis of the rotation taking orientation ``before`` to ``after`` (quaternions)."""
    turn = np.zeros(4)
    mujoco.mju_mulQuat(turn, after, before * np.array([1.0, -1.0, -1.0, -1.0]))
    return turn[1:] / np.linalg.norm(turn[1:])


def test_the_centred_twist_rolls_the_cylinder_about_its_axis() -> None:
    # The cylinder lies along x, the axis the twist rolls about: across it, the twist dropped it.
    postures = load_postures("cylinder_40")
    with Rig.from_config(seed_rig_config(object={"shape": "cylinder", "size": 0.04})) as rig:
        world = world_of(rig)
        start: list[np.ndarray] = []
        outcome = run_episode(rig, InterpolationSkill(postures), postures, TWIST,
                              on_start=lambda _: start.append(world.data.body("object").xquat.copy()))
        assert outcome.success, outcome.reason
        axis = roll_axis(start[0], world.data.body("object").xquat)
        cylinder_axis = world.data.geom("object").xmat.reshape(3, 3)[:, 2]
        assert abs(axis @ cylinder_axis) > 0.9  # rolled about its own axis, not tipped
        assert abs(cylinder_axis[0]) > 0.9


def test_an_object_the_twist_drops_is_a_clear_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["postures", "--shape", "cube"]) == 2
    assert "handsdk postures:" in capsys.readouterr().err
