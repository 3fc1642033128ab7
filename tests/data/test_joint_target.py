"""``joint_target="commanded"``: the joint outputs learn the targets that were sent."""

import numpy as np
import pytest
import torch

from handsdk.data.datasets import SequenceDataset, TransitionDataset
from handsdk.data.episode import Episode, episode_paths
from handsdk.data.features import JOINT_NAMES


def sent_targets(path) -> np.ndarray:
    ep = Episode.open(path)
    names = list(ep.attrs["hand"]["joint_names"])
    return ep.steps.action[:, [names.index(j) for j in JOINT_NAMES]]


def test_transitions_pair_each_state_with_the_command_sent_there(recorded):
    paths = episode_paths(recorded, include_partial=False)
    measured = TransitionDataset(paths)
    commanded = TransitionDataset(paths, normalizer=measured.normalizer, joint_target="commanded")
    k = int(commanded.steps[5])
    expected = measured.normalizer.normalise("joints", sent_targets(paths[0])[k])
    np.testing.assert_allclose(commanded[5]["next_joints"].numpy(), expected, atol=1e-6)
    torch.testing.assert_close(commanded[5]["next_wrench"], measured[5]["next_wrench"])


def test_sequences_carry_the_commands_under_the_same_mask(recorded):
    paths = episode_paths(recorded, include_partial=False)
    seq = SequenceDataset(paths, joint_target="commanded")
    item = seq[0]
    n = int(item["mask"].sum())
    expected = seq.normalizer.normalise("joints", sent_targets(paths[0])[:n])
    np.testing.assert_allclose(item["next_joints"][:n].numpy(), expected, atol=1e-6)


def test_an_unknown_joint_target_is_refused(recorded):
    with pytest.raises(ValueError, match="joint_target"):
        TransitionDataset(episode_paths(recorded, include_partial=False), joint_target="wished")


def test_max_steps_keeps_the_first_steps_of_each_trial(recorded):
    paths = episode_paths(recorded, include_partial=False)
    full = SequenceDataset(paths, joint_target="commanded")
    n_full = int(full[0]["mask"].sum())
    short = SequenceDataset(paths, joint_target="commanded", max_steps=10)
    item = short[0]
    assert int(item["mask"].sum()) == 9 < n_full  # 10 steps make 9 (step, next) pairs
    expected = short.normalizer.normalise("joints", sent_targets(paths[0])[:9])
    np.testing.assert_allclose(item["next_joints"][:9].numpy(), expected, atol=1e-6)
    steps = TransitionDataset(paths, max_steps=10)
    assert len(steps) == 9 * len(paths)
    with pytest.raises(ValueError, match="max_steps"):
        TransitionDataset(paths, max_steps=1)


def test_episode_folders_are_searched_with_their_sub_folders(recorded, tmp_path):
    import shutil

    files = episode_paths(recorded, include_partial=False)
    nested = tmp_path / "collect" / "twist"
    nested.mkdir(parents=True)
    for path in files:
        shutil.copy(path, nested / path.name)
    assert [p.name for p in episode_paths(tmp_path / "collect", include_partial=False)] == [p.name for p in files]


def test_corrections_are_the_commands_minus_posture_interpolation(tmp_path):
    from handsdk.data.features import step_arrays
    from handsdk.data.recorder import Recorder
    from handsdk.skills.postures import load_postures
    from tests.data.data_rigs import fake_rig, sine_policy

    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
        path = rec.run_episode(sine_policy(), 30, task="twist", task_parameter=-1.0, postures="sphere_40",
                               controller="sine")
    arrays = step_arrays(Episode.open(path))
    postures = load_postures("sphere_40")
    active = [0, 1, 2, 3, 12, 13, 14, 15]
    # action k is the (k+1)-th control step of 10 ms
    np.testing.assert_allclose(arrays.nominal[4], postures.interpolated(-1.0, 0.05)[active])
    np.testing.assert_allclose(arrays.corrections(), arrays.commands - arrays.nominal)
    seq = SequenceDataset([path], joint_target="correction")
    item = seq[0]
    n = int(item["mask"].sum())
    expected = seq.normalizer.normalise("correction", arrays.corrections()[:n])
    np.testing.assert_allclose(item["next_joints"][:n].numpy(), expected, atol=1e-6)
    assert "correction" in seq.normalizer.ranges
    # the goal's correction implied at each step: the correction over the motion's progress
    np.testing.assert_allclose(arrays.progress[:3], np.array([1, 2, 3]) * 0.01 / postures.duration)
    np.testing.assert_allclose(arrays.goal_corrections(), arrays.corrections() / arrays.progress[:, None])
    goal = SequenceDataset([path], joint_target="goal_correction")[0]
    expected = SequenceDataset([path], joint_target="goal_correction").normalizer.normalise(
        "goal_correction", arrays.goal_corrections()[:n])
    np.testing.assert_allclose(goal["next_joints"][:n].numpy(), expected, atol=1e-6)


def test_episodes_without_designed_postures_give_no_corrections(recorded):
    from handsdk.interfaces.errors import ConfigurationError

    with pytest.raises(ConfigurationError, match="names no"):
        TransitionDataset(episode_paths(recorded, include_partial=False), joint_target="correction")


def test_postures_designed_by_collect_are_found_beside_the_episodes(tmp_path):
    import json

    from handsdk.data.features import POSTURES_FOLDER, step_arrays
    from handsdk.data.recorder import Recorder
    from handsdk.skills.postures import load_postures
    from tests.data.data_rigs import fake_rig, sine_policy

    with fake_rig() as rig, Recorder(rig, tmp_path / "collect" / "push", progress=False) as rec:
        path = rec.run_episode(sine_policy(), 20, task="push", task_parameter=1.0, postures="egg_41",
                               controller="sine")
    assert step_arrays(Episode.open(path)).nominal is None  # not shipped, not saved yet
    designed = load_postures("sphere_40").to_dict() | {"name": "egg_41"}
    (tmp_path / "collect" / POSTURES_FOLDER).mkdir()
    (tmp_path / "collect" / POSTURES_FOLDER / "egg_41.json").write_text(json.dumps(designed))
    arrays = step_arrays(Episode.open(path))
    np.testing.assert_allclose(arrays.nominal[0], load_postures("sphere_40").interpolated(1.0, 0.01)[
        [0, 1, 2, 3, 12, 13, 14, 15]])


def test_the_designed_motion_starts_where_a_guarded_close_left_the_grasp(tmp_path):
    from handsdk.data.episode import update_metadata
    from handsdk.data.features import REACHED_START, step_arrays
    from handsdk.data.recorder import Recorder
    from handsdk.skills.postures import load_postures
    from tests.data.data_rigs import fake_rig, sine_policy

    with fake_rig() as rig, Recorder(rig, tmp_path, progress=False) as rec:
        path = rec.run_episode(sine_policy(), 30, task="push", task_parameter=1.0, postures="sphere_40",
                               controller="sine")
    postures = load_postures("sphere_40")
    active = [0, 1, 2, 3, 12, 13, 14, 15]
    before = step_arrays(Episode.open(path)).nominal
    reached = postures.start.copy()
    reached[[1, 13]] += 0.02  # index j1 and thumb j2 flexed on by the close
    update_metadata(path, outcome={"extra": {REACHED_START: reached.tolist()}})
    after = step_arrays(Episode.open(path)).nominal
    np.testing.assert_allclose(after[4], postures.starting_at(reached).interpolated(1.0, 0.05)[active])
    moved = after - before  # the start's difference, fading out over the motion
    assert moved[0, 1] > 0.019 and moved[0, 0] == pytest.approx(0.0)
    assert moved[-1, 1] < moved[0, 1]
