"""The Gymnasium environments: every registered id passes Gymnasium's own checker, episodes are
the tasks' trials (reset places and grasps, actions go through the safety layer, rewards and
ends come from the judge), seeds reproduce them, and the vectorised versions agree."""

from __future__ import annotations

import warnings
from collections.abc import Iterator

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import handsdk.gym  # noqa: E402
from handsdk.control.interpolation import interpolate  # noqa: E402
from handsdk.gym.env import DROP_REWARD, SUCCESS_REWARD, HandEnv  # noqa: E402
from handsdk.hands import allegro  # noqa: E402
from handsdk.interfaces import ConfigurationError  # noqa: E402

UNBOUNDED = "observation space m"  # gymnasium's advice on infinite Box bounds: a sensor's reading is unbounded


@pytest.fixture
def twist() -> Iterator[HandEnv]:
    env = gymnasium.make("handsdk/Twist-v0")
    yield env.unwrapped
    env.close()


def test_every_task_is_registered() -> None:
    assert set(handsdk.gym.ENV_IDS) == {"handsdk/Twist-v0", "handsdk/Push-v0", "handsdk/Translate-v0"}
    assert all(i in gymnasium.registry for i in handsdk.gym.ENV_IDS)


@pytest.mark.parametrize("env_id", ["handsdk/Twist-v0", "handsdk/Push-v0", "handsdk/Translate-v0"])
def test_check_env_passes(env_id: str) -> None:
    env = gymnasium.make(env_id)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
        others = [str(w.message) for w in caught if UNBOUNDED not in str(w.message)]
        assert others == []
    finally:
        env.close()


def test_observation_holds_the_devices_samples(twist: HandEnv) -> None:
    obs, info = twist.reset(seed=3)
    assert twist.observation_space.contains(obs)
    assert set(obs["taxel_forces"]) == set(obs["force_torque"]) == {"index", "thumb"}
    sample = twist.rig.observe()
    np.testing.assert_array_equal(obs["joint_positions"], sample.hand.positions)  # no step between them
    assert obs["taxel_forces"]["index"].shape == (24, 3)
    assert obs["taxel_forces"]["index"][:, 2].sum() > 0  # the grasp presses on the pad
    assert not info["dropped"] and info["steps"] == 0


def test_reset_seed_reproduces_the_episode(twist: HandEnv) -> None:
    first, info = twist.reset(seed=11)
    action = np.full(twist.action_space.shape, 0.3, dtype=np.float32)
    after = twist.step(action)[0]
    again, info_again = twist.reset(seed=11)
    np.testing.assert_array_equal(info["offset"], info_again["offset"])
    for key in ("joint_positions", "joint_velocities"):
        np.testing.assert_array_equal(first[key], again[key])
    np.testing.assert_array_equal(first["taxel_forces"]["thumb"], again["taxel_forces"]["thumb"])
    np.testing.assert_array_equal(after["force_torque"]["index"], twist.step(action)[0]["force_torque"]["index"])
    other = twist.reset(seed=12)[1]
    assert not np.array_equal(info["offset"], other["offset"])
    assert np.max(np.abs(other["offset"][:2])) <= twist.offset_range


def test_actions_change_the_active_joints_targets_through_the_safety_layer(twist: HandEnv) -> None:
    twist.reset(seed=0, options={"offset": (0.0, 0.0, 0.0)})
    start = twist.postures.start
    twist.step(np.zeros(twist.action_space.shape, dtype=np.float32))
    np.testing.assert_allclose(twist.rig.hand.last_sent.positions, start)  # a zero action holds the grasp
    action = np.linspace(-1, 1, twist.action_space.shape[0]).astype(np.float32)
    twist.step(action)
    sent = twist.rig.hand.last_sent.positions
    active = np.array(allegro.INDEX + allegro.THUMB)
    spec = twist.rig.hand.spec
    expected = np.clip(start[active] + action * 0.01, spec.lower[active], spec.upper[active])
    np.testing.assert_allclose(sent[active], expected, atol=1e-12)
    others = np.setdiff1d(np.arange(16), active)
    np.testing.assert_array_equal(sent[others], start[others])
    # pushed past a joint limit, the target stops at it
    for _ in range(400):
        twist.step(np.ones(twist.action_space.shape, dtype=np.float32))
    assert np.all(twist.rig.hand.last_sent.positions[active] <= spec.upper[active])


def test_opening_the_fingers_drops_the_object_and_ends_the_episode(twist: HandEnv) -> None:
    twist.reset(seed=0, options={"offset": (0.0, 0.0, 0.0)})
    active = list(allegro.INDEX + allegro.THUMB)
    action = np.zeros(twist.action_space.shape, dtype=np.float32)
    for joint in allegro.CLOSING_JOINTS:
        action[active.index(joint)] = -1.0
    for _ in range(200):
        _, reward, terminated, truncated, info = twist.step(action)
        if terminated:
            break
    assert terminated and not truncated
    assert info["dropped"] and reward == DROP_REWARD


def test_holding_still_is_shaped_and_truncated_at_the_task_limit(twist: HandEnv) -> None:
    twist.reset(seed=0, options={"offset": (0.0, 0.0, 0.0)})
    hold = np.zeros(twist.action_space.shape, dtype=np.float32)
    limit = twist.task.step_limit(twist.rig.period)
    rewards = []
    for _ in range(limit):
        _, reward, terminated, truncated, info = twist.step(hold)
        rewards.append(reward)
        assert not terminated
    assert truncated and info["steps"] == limit
    assert all(-0.01 <= r < 0 for r in rewards)  # the contacts stay away from the twist's goal
    assert not info["success"]


def test_the_interpolation_as_actions_succeeds(twist: HandEnv) -> None:
    """The seeds' baseline, sent as target changes, ends the centred twist in success (+1 at
    the step limit, where the trial is judged)."""
    twist.reset(seed=0, options={"offset": (0.0, 0.0, 0.0)})
    postures, active = twist.postures, np.array(allegro.INDEX + allegro.THUMB)
    goal = postures.goal(-1.0)
    steps = round(postures.duration / twist.rig.period)
    outcome = None
    for k in range(twist.task.step_limit(twist.rig.period)):
        wanted = interpolate(postures.start, goal, (k + 1) / steps)
        change = (wanted - twist.rig.hand.last_sent.positions)[active] / 0.01
        _, reward, terminated, truncated, info = twist.step(np.clip(change, -1, 1).astype(np.float32))
        if terminated or truncated:
            outcome = (reward, terminated, info)
            break
    assert outcome is not None
    reward, terminated, info = outcome
    assert not terminated and info["success"] and SUCCESS_REWARD - 0.01 <= reward < SUCCESS_REWARD, info
    assert info["steps"] == twist.task.step_limit(twist.rig.period)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vectorised_envs_batch_the_observations(mode: str) -> None:
    envs = gymnasium.make_vec("handsdk/Push-v0", num_envs=2, vectorization_mode=mode)
    try:
        obs, _ = envs.reset(seed=[5, 6])
        assert obs["joint_positions"].shape == (2, 16)
        assert obs["taxel_forces"]["index"].shape == (2, 24, 3)
        actions = np.zeros((2, envs.single_action_space.shape[0]), dtype=np.float32)
        obs, rewards, terminated, truncated, _ = envs.step(actions)
        assert rewards.shape == (2,) and not terminated.any() and not truncated.any()
        assert not np.array_equal(obs["joint_positions"][0], obs["joint_positions"][1])  # two offsets
    finally:
        envs.close()


def test_sync_and_async_agree_for_the_same_seeds() -> None:
    results = []
    for mode in ("sync", "async"):
        envs = gymnasium.make_vec("handsdk/Twist-v0", num_envs=2, vectorization_mode=mode)
        try:
            envs.reset(seed=[1, 2])
            actions = np.full((2, envs.single_action_space.shape[0]), 0.2, dtype=np.float32)
            results.append(envs.step(actions)[0]["force_torque"]["thumb"])
        finally:
            envs.close()
    np.testing.assert_array_equal(results[0], results[1])


def test_bad_actions_and_settings_are_refused(twist: HandEnv) -> None:
    twist.reset(seed=0)
    with pytest.raises(ConfigurationError, match="action"):
        twist.step(np.full(3, 0.1, dtype=np.float32))
    with pytest.raises(ConfigurationError, match="action"):
        twist.step(np.full(twist.action_space.shape, np.nan, dtype=np.float32))
    with pytest.raises(ConfigurationError, match="action_scale"):
        gymnasium.make("handsdk/Twist-v0", action_scale=1.0)
    with pytest.raises(ConfigurationError, match="pyramid"):
        gymnasium.make("handsdk/Translate-v0", object="pyramid_40")
    with pytest.raises(ConfigurationError, match="offset_range"):
        gymnasium.make("handsdk/Push-v0", offset_range=-0.001)
