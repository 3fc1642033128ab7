"""The kinematic action filter: a few hundred or fewer postures out of billions, each satisfying
the box and facing constraints and free of finger collisions."""

from __future__ import annotations

import math

import numpy as np

from handsdk.hands import allegro
from handsdk.roll_stick.actions import BOX_X, BOX_Y, GRID_STEP, SQUEEZE, ActionSet, grid_size, joint_grid
from handsdk.roll_stick.scene import MOVING, RollScene
from handsdk.sim.entities.round_tip import TIP_RADIUS
from handsdk.sim.entities.stick import STICK_RADIUS


def test_the_grid_spans_each_range_in_steps_of_a_tenth() -> None:
    grid = joint_grid(allegro.THUMB[0])
    assert np.allclose(np.diff(grid), GRID_STEP)
    assert grid[0] == allegro.LOWER[allegro.THUMB[0]] and grid[-1] <= allegro.UPPER[allegro.THUMB[0]]
    expected = math.prod(math.floor((allegro.UPPER[j] - allegro.LOWER[j]) / GRID_STEP + 1e-9) + 1
                         for j in allegro.INDEX + allegro.THUMB)
    assert grid_size() == expected > 1e9


def test_the_filter_keeps_few_postures_inside_the_box(action_set: ActionSet) -> None:
    assert 20 <= len(action_set) <= 2000
    tips = action_set.tip_in_gel
    gap = TIP_RADIUS + 2 * STICK_RADIUS
    assert np.all(np.abs(tips[:, 0]) <= BOX_X) and np.all(np.abs(tips[:, 1]) <= BOX_Y)
    assert np.all((tips[:, 2] >= gap - SQUEEZE[1]) & (tips[:, 2] <= gap - SQUEEZE[0]))
    lower, upper = allegro.LOWER[list(MOVING)], allegro.UPPER[list(MOVING)]
    assert np.all((action_set.actions >= lower - 1e-9) & (action_set.actions <= upper + 1e-9))


def test_kept_postures_put_the_index_tip_where_forward_kinematics_says(stick_scene: RollScene,
                                                                       action_set: ActionSet) -> None:
    import mujoco

    from handsdk.roll_stick.scene import full_posture

    for k in (0, len(action_set) // 2, len(action_set) - 1):
        stick_scene.pose_hand(full_posture(action_set.actions[k]))
        mujoco.mj_kinematics(stick_scene.model, stick_scene.data)
        origin, axes = stick_scene.gel_frame()
        local = axes.T @ (stick_scene.index_pad_centre() - origin)
        assert np.allclose(local, action_set.tip_in_gel[k], atol=1e-9)
