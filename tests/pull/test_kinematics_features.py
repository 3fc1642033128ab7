"""The batched kinematic model matches MuJoCo's, and Table I's features mean what they say."""

from __future__ import annotations

from functools import cache

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.hands import twendy_one as t1
from handsdk.pull.features import FEATURE_NAMES, grasp_features, simple_features
from handsdk.pull.kinematics import twendy_kinematics
from handsdk.sim.twendy_world import TwendySimConfig, TwendyWorld

SPRINGS = [t1.SPRING_JOINTS.index("index_mp1"), t1.SPRING_JOINTS.index("index_dip")]


@cache
def _world() -> TwendyWorld:
    return TwendyWorld(TwendySimConfig.ideal())


@pytest.fixture
def world() -> TwendyWorld:
    return _world()


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_batched_kinematics_matches_mujoco(seed: int) -> None:
    world = _world()
    rng = np.random.default_rng(seed)
    motors = t1.HOME + rng.normal(0.0, 0.4, 13)
    springs = rng.normal(0.0, 0.15, 6)
    world.set_kinematics(motors)
    world.data.qpos[world._spring_q] = -springs
    mujoco.mj_kinematics(world.model, world.data)
    frames = twendy_kinematics().frames(motors[list(t1.ACTIVE_MOTORS)][None], springs[SPRINGS][None])
    for finger in ("index", "thumb"):
        site = world.data.site(f"{finger}_ft")
        np.testing.assert_allclose(frames[f"{finger}_rot"][0], site.xmat.reshape(3, 3), atol=1e-9)
        np.testing.assert_allclose(frames[f"{finger}_pad"][0], world.data.site(f"{finger}_pad_centre").xpos, atol=1e-9)


def _opposed_state(world: TwendyWorld) -> tuple[np.ndarray, np.ndarray]:
    """Home posture with each fingertip pushed towards the other's pad by 2 N (sensor frame)."""
    motors = t1.HOME[list(t1.ACTIVE_MOTORS)]
    f = twendy_kinematics().frames(motors[None], np.zeros((1, 2)))
    towards = f["thumb_pad"][0] - f["index_pad"][0]
    towards /= np.linalg.norm(towards)
    touch = np.zeros(14)
    touch[0:3] = f["index_rot"][0].T @ (2.0 * towards)
    touch[6:9] = f["thumb_rot"][0].T @ (-2.0 * towards)
    return motors, touch


def test_opposed_forces_read_as_opposed(world: TwendyWorld) -> None:
    motors, touch = _opposed_state(world)
    angle, fi, ft = simple_features(motors, touch)
    assert angle == pytest.approx(180.0, abs=1e-6)
    assert (fi, ft) == (pytest.approx(2.0), pytest.approx(2.0))
    features = dict(zip(FEATURE_NAMES, grasp_features(motors, touch, [3.0, 4.0])[0], strict=True))
    assert features["index force towards thumb"] == pytest.approx(2.0)
    assert features["thumb force towards index"] == pytest.approx(2.0)
    assert features["index skin sum"] == 3.0 and features["thumb skin sum"] == 4.0


def test_the_springs_absorb_the_index_flexion_errors_but_not_its_abduction(world: TwendyWorld) -> None:
    motors, touch = _opposed_state(world)
    features = dict(zip(FEATURE_NAMES, grasp_features(motors, touch, [0.0, 0.0])[0], strict=True))
    for joint in ("index mp1", "index pip"):  # flexion in the index's sagittal plane
        assert features[f"severity {joint} (springs)"] < 1e-9 < features[f"severity {joint} (no springs)"]
        assert features[f"MP spring effect {joint}"] > 0.0
    assert features["severity index mp2 (springs)"] > 1e-4  # abduction leaves the plane
    assert features["severity sum (no springs)"] == pytest.approx(
        sum(features[f"severity {j} (no springs)"] for j in ("index mp2", "index mp1", "index pip", "thumb cm1",
                                                             "thumb cm2", "thumb mp", "thumb ip")))
    assert len(FEATURE_NAMES) == 58
