"""Fingertip forward kinematics against the published chain (reference/allegro.md §3).

The chain below is typed in again from the reference (not imported from the model code), so a
slip in the MJCF entity shows up here. Checked over the whole joint range, limits included.
"""

import mujoco
import numpy as np
import pytest

from handsdk.hands import allegro
from handsdk.sim.config import SimConfig
from handsdk.sim.world import PALM_POS, World


def quat_to_matrix(q):
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def axis_angle(axis, angle):
    axis = np.asarray(axis, dtype=float)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


# reference/allegro.md §3, right_hand.xml: base pose, then (offset, axis) per joint, then tip.
PUBLISHED = {
    "index": (((0, 0.0435, -0.001542), (0.999048, -0.0436194, 0, 0)),
              [((0, 0, 0), (0, 0, 1)), ((0, 0, 0.0164), (0, 1, 0)), ((0, 0, 0.054), (0, 1, 0)),
               ((0, 0, 0.0384), (0, 1, 0))], 0.0267),
    "middle": (((0, 0, 0.0007), (1, 0, 0, 0)),
               [((0, 0, 0), (0, 0, 1)), ((0, 0, 0.0164), (0, 1, 0)), ((0, 0, 0.054), (0, 1, 0)),
                ((0, 0, 0.0384), (0, 1, 0))], 0.0267),
    "ring": (((0, -0.0435, -0.001542), (0.999048, 0.0436194, 0, 0)),
             [((0, 0, 0), (0, 0, 1)), ((0, 0, 0.0164), (0, 1, 0)), ((0, 0, 0.054), (0, 1, 0)),
              ((0, 0, 0.0384), (0, 1, 0))], 0.0267),
    "thumb": (((-0.0182, 0.019333, -0.045987), (0.477714, -0.521334, -0.521334, -0.477714)),
              [((0, 0, 0), (-1, 0, 0)), ((-0.027, 0.005, 0.0399), (0, 0, 1)),
               ((0, 0, 0.0177), (0, 1, 0)), ((0, 0, 0.0514), (0, 1, 0))], 0.0423),
}


def published_tip(finger, q4):
    (base_pos, base_quat), chain, tip = PUBLISHED[finger]
    R = np.eye(3)  # palm upright in the world (our scene), at PALM_POS
    p = np.array(PALM_POS, dtype=float)
    p = p + R @ np.array(base_pos)
    R = R @ quat_to_matrix(base_quat)
    for (offset, axis), angle in zip(chain, q4):
        p = p + R @ np.array(offset, dtype=float)
        R = R @ axis_angle(axis, angle)
    return p + R @ np.array([0, 0, tip])


@pytest.fixture(scope="module")
def world():
    return World(SimConfig.ideal())


def test_the_model_is_in_radians(world):
    assert world.spec.compiler.degree is False
    for i, name in enumerate(allegro.JOINT_NAMES):
        np.testing.assert_allclose(world.model.joint(name).range, [allegro.LOWER[i], allegro.UPPER[i]])


@pytest.mark.parametrize("finger", list(PUBLISHED))
def test_fingertips_match_published_kinematics_within_1_mm(world, finger):
    rng = np.random.default_rng(7)
    j = allegro.FINGERS.index(finger) * 4
    lo, hi = allegro.LOWER[j:j + 4], allegro.UPPER[j:j + 4]
    samples = [lo, hi, (lo + hi) / 2] + [rng.uniform(lo, hi) for _ in range(300)]
    qadr = [world.model.jnt_qposadr[world.model.joint(n).id] for n in allegro.JOINT_NAMES[j:j + 4]]
    worst = 0.0
    for q4 in samples:
        world.data.qpos[qadr] = q4
        mujoco.mj_kinematics(world.model, world.data)
        sim = world.data.site(f"{finger}_tip").xpos
        worst = max(worst, float(np.linalg.norm(sim - published_tip(finger, q4))))
    assert worst < 1e-3, f"{finger}: worst fingertip error {worst * 1e3:.3f} mm"
