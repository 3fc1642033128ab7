"""Learner rollouts labelled by an expert (DAgger), and fine-tuning on them."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.cli import main
from handsdk.config import seed_rig_config
from handsdk.data.datasets import SequenceDataset, TransitionDataset
from handsdk.data.episode import Episode, episode_paths, open_episodes, read_metadata, update_metadata
from handsdk.data.features import GRASP_LOST_MARGIN, StepArrays, step_arrays
from handsdk.demonstrations.dagger import BlendedSkill, RelabelReport, relabel_rollouts
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.card import read_card, save_controller, shipped_path
from handsdk.models.normalisation import Normalisation
from handsdk.models.policy import ControllerPolicy
from handsdk.rig import Rig
from handsdk.sim.tasks import place_and_grasp
from handsdk.skills.base import PUSH, TWIST
from handsdk.skills.correction_map import ACTIVE, CorrectionMap, load_correction_maps, shipped_map
from handsdk.skills.learned import LearnedSkill
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")


@pytest.fixture(scope="module")
def rollouts(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rollouts")
    assert main(["rollouts", "--learner", "pretrained:twist_push", "--out", str(out), "--tasks", "twist",
                 "--trials", "3", "--seed", "5", "--quiet"]) == 0
    return out


def test_each_rollout_is_labelled_with_the_experts_correction_at_its_true_offset(rollouts: Path) -> None:
    expert = load_correction_maps(shipped_map())[0][TWIST]
    episodes = list(open_episodes(rollouts / "twist"))
    assert len(episodes) == 3
    report = json.loads((rollouts / "rollouts.json").read_text())
    assert report[0]["kept"] == 3 and report[0]["learner"] == "pretrained:twist_push"
    for ep in episodes:
        offset = np.asarray(ep.attrs["stage_offset"], dtype=float)
        label = np.asarray(ep.outcome["extra"]["expert_goal_correction"])
        np.testing.assert_allclose(label, expert((offset[0], offset[1], 0.04)))
        assert ep.attrs["controller"] == "dagger" and ep.outcome["grasped"]
        arrays = step_arrays(ep)
        assert arrays.progress is not None
        # a rollout ends when the learner does: its motion and the hold after it
        assert len(arrays) == round((POSTURES.duration + 0.5) / 0.01)
        # the targets are the expert's (its goal times the motion's progress), not what was sent
        np.testing.assert_allclose(arrays.corrections(), arrays.progress[:, None] * label[None, :])
        np.testing.assert_allclose(arrays.goal_corrections()[-1], label)
        assert not np.allclose(arrays.commands - arrays.nominal, arrays.corrections(), atol=1e-3)


def test_rollouts_refuse_joint_targets_they_do_not_demonstrate(rollouts: Path) -> None:
    paths = episode_paths(rollouts / "twist")
    with pytest.raises(ConfigurationError, match="labelled by an expert"):
        TransitionDataset(paths, joint_target="measured")
    with pytest.raises(ConfigurationError, match="commanded"):
        SequenceDataset(paths, joint_target="commanded")
    assert len(SequenceDataset(paths, joint_target="correction")) == 3


def test_fine_tuning_keeps_the_controllers_network_and_normalisation(rollouts: Path, tmp_path: Path) -> None:
    assert main(["train", "--data", str(rollouts), "--init", "pretrained:twist_push", "--epochs", "1",
                 "--max-steps", "60", "--val-fraction", "0", "--out", str(tmp_path), "--quiet"]) == 0
    shipped, tuned = read_card(shipped_path("twist_push")), read_card(tmp_path / "seed002-III")
    assert tuned.kwargs == shipped.kwargs and tuned.inputs.joint_output == "correction"
    assert tuned.normalisation == shipped.normalisation
    assert "fine-tuned from pretrained:twist_push" in tuned.data.notes
    before = ControllerPolicy.pretrained("twist_push").model.state_dict()
    after = ControllerPolicy.from_file(tmp_path / "seed002-III").model.state_dict()
    assert any(not np.allclose(before[k].numpy(), after[k].numpy(), atol=1e-6) for k in before)


def test_an_anchored_fine_tune_records_its_anchor_and_needs_an_initial_network(rollouts: Path, tmp_path: Path,
                                                                               capsys: pytest.CaptureFixture[str]) -> None:
    args = ["train", "--data", str(rollouts), "--epochs", "1", "--max-steps", "60", "--val-fraction", "0", "--quiet"]
    init = ["--init", "pretrained:twist_push"]
    assert main(args + init + ["--anchor", "0.5", "--out", str(tmp_path / "a")]) == 0
    assert read_card(tmp_path / "a" / "seed002-III").training["anchor"] == 0.5
    assert main(args + ["--joint-target", "correction", "--anchor", "0.5", "--out", str(tmp_path / "b")]) == 2
    assert "give --init" in capsys.readouterr().err
    assert main(args + init + ["--anchor", "-1", "--out", str(tmp_path / "c")]) == 2
    assert "anchor: Input should be greater than or equal to 0" in capsys.readouterr().err


def test_distilled_rollouts_learn_the_initial_networks_own_joints(rollouts: Path, tmp_path: Path,
                                                                  capsys: pytest.CaptureFixture[str]) -> None:
    # a step too small to move the weights, a loss on the joints alone: the validation loss (no
    # dropout) is how far the held-out trial's targets lie from what the initial network predicts
    args = ["train", "--data", str(rollouts), "--init", "pretrained:twist_push", "--epochs", "1", "--max-steps", "60",
            "--val-fraction", "0.34", "--lr", "1e-12", "--part-weight", "wrench=0", "--part-weight", "tactile=0",
            "--quiet"]
    assert main(args + ["--out", str(tmp_path / "labels")]) == 0
    assert main(args + ["--out", str(tmp_path / "own"), "--distil", str(rollouts / "twist")]) == 0
    labels, own = read_card(tmp_path / "labels" / "seed002-III"), read_card(tmp_path / "own" / "seed002-III")
    assert f"joint targets under {rollouts / 'twist'} from the initial network" in own.data.notes
    assert own.data.n_val == 1 and own.metrics.val_loss is not None and labels.metrics.val_loss is not None
    assert own.metrics.val_loss < 1e-9 < 1e-4 < labels.metrics.val_loss  # its own joints cost nothing
    assert main(args + ["--out", str(tmp_path / "x"), "--distil", str(tmp_path)]) == 2
    assert "not among --data" in capsys.readouterr().err
    no_init = ["train", "--data", str(rollouts), "--joint-target", "correction", "--distil", str(rollouts),
               "--out", str(tmp_path / "y"), "--quiet"]
    assert main(no_init) == 2
    assert "needs --init" in capsys.readouterr().err


def test_distilled_rollouts_learn_a_named_teachers_joints(rollouts: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    # a teacher that predicts other joints than the initial network: the held-out trial's
    # targets are its predictions, so the (unmoved) student's validation loss is no longer zero
    shipped = ControllerPolicy.pretrained("twist_push")
    state = {k: v + 0.05 * torch.randn_like(v) if k.startswith("head.") else v
             for k, v in shipped.model.state_dict().items()}
    shipped.model.load_state_dict(state)
    save_controller(tmp_path / "teacher", shipped.model, shipped.card)
    args = ["train", "--data", str(rollouts), "--init", "pretrained:twist_push", "--epochs", "1", "--max-steps", "60",
            "--val-fraction", "0.34", "--lr", "1e-12", "--part-weight", "wrench=0", "--part-weight", "tactile=0",
            "--distil", str(rollouts), "--quiet"]
    assert main(args + ["--teacher", str(tmp_path / "teacher"), "--out", str(tmp_path / "taught")]) == 0
    taught = read_card(tmp_path / "taught" / "seed002-III")
    assert f"from {tmp_path / 'teacher'} (distilled)" in taught.data.notes
    assert taught.metrics.val_loss is not None and taught.metrics.val_loss > 1e-6
    assert main(args[:-3] + ["--quiet", "--teacher", str(tmp_path / "teacher"), "--out", str(tmp_path / "x")]) == 2
    assert "name them with --distil" in capsys.readouterr().err
    other = shipped.card.model_copy(update={"normalisation": Normalisation()})
    save_controller(tmp_path / "stranger", shipped.model, other)
    assert main(args + ["--teacher", str(tmp_path / "stranger"), "--out", str(tmp_path / "y")]) == 2
    assert "differ in their normalisation" in capsys.readouterr().err


def test_fine_tuning_refuses_new_network_arguments(rollouts: Path, tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--data", str(rollouts), "--init", "pretrained:twist_push", "--model-arg", "dropout=0.1",
                 "--out", str(tmp_path)]) == 2
    assert "--model-arg" in capsys.readouterr().err


def test_a_full_blend_commands_the_expert_and_none_the_learner() -> None:
    label = np.linspace(-0.1, 0.1, 8)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        place_and_grasp(rig, POSTURES, (0.002, -0.001, 0.0))
        obs = rig.observe()
        for mix in (0.0, 1.0):
            # two policies: skills made from one share its LSTM state
            learner = LearnedSkill(ControllerPolicy.pretrained("twist_push"), POSTURES, task=TWIST)
            alone = LearnedSkill(ControllerPolicy.pretrained("twist_push"), POSTURES, task=TWIST)
            blended = BlendedSkill(learner, label, mix)
            blended.reset(obs, TWIST)
            alone.reset(obs, TWIST)
            for k in range(1, 6):
                got = np.asarray(blended.step(obs).positions)
                learned = np.asarray(alone.step(obs).positions)
                expert = POSTURES.interpolated(TWIST, k * 0.01)[ACTIVE] + label * k * 0.01 / POSTURES.duration
                np.testing.assert_allclose(got[ACTIVE], expert if mix else learned[ACTIVE], atol=1e-9)
            assert blended.info.steps == 5


@pytest.mark.parametrize("mix", [-0.1, 1.5])
def test_a_blend_outside_zero_to_one_is_refused(mix: float) -> None:
    learner = LearnedSkill(ControllerPolicy.pretrained("twist_push"), POSTURES, task=TWIST)
    with pytest.raises(ValueError, match="mix"):
        BlendedSkill(learner, np.zeros(8), mix)


def test_rollouts_name_a_missing_learner_or_expert(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["rollouts", "--learner", str(tmp_path / "none"), "--out", str(tmp_path)]) == 2
    assert main(["rollouts", "--learner", "pretrained:twist_push", "--expert", str(tmp_path / "none"),
                 "--out", str(tmp_path)]) == 2
    assert "handsdk rollouts:" in capsys.readouterr().err


def test_rollouts_on_designed_postures_keep_them_for_training(tmp_path: Path) -> None:
    # no postures ship for the egg: they are designed, and correction targets need them
    assert main(["rollouts", "--learner", "pretrained:twist_push", "--out", str(tmp_path), "--tasks", "push",
                 "--object", "egg_40", "--trials", "1", "--seed", "5", "--quiet"]) == 0
    assert (tmp_path / "postures" / "egg_40.json").is_file()
    dataset = SequenceDataset(episode_paths(tmp_path / "push"), joint_target="correction")
    assert len(dataset) == 1


def test_rollouts_refuse_a_task_the_objects_postures_lack(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # the cube does not roll: its postures have a push goal and no twist goal
    assert main(["rollouts", "--learner", "pretrained:twist_push", "--out", str(tmp_path), "--tasks", "twist",
                 "--object", "cube_40", "--trials", "1", "--quiet"]) == 2
    assert "dropped" in capsys.readouterr().err and not any(tmp_path.iterdir())


def test_relabelling_gives_each_rollout_the_new_experts_label(rollouts: Path, tmp_path: Path) -> None:
    copy = tmp_path / "rollouts"
    shutil.copytree(rollouts, copy)
    paths = episode_paths(copy / "twist")
    before = [np.asarray(ep.outcome["extra"]["expert_goal_correction"]) for ep in map(Episode.open, paths)]
    constant = CorrectionMap(np.array([[0.0, 0.0, 0.04]]), np.full((1, 8), 0.05), reach=1.0)
    assert relabel_rollouts(paths, {PUSH: constant}) == RelabelReport(0, 3)  # no twist map: untouched
    egg_map = dataclasses.replace(constant, objects=("egg_40",))
    assert relabel_rollouts(paths, {TWIST: egg_map}) == RelabelReport(0, 3)  # another object's map
    assert relabel_rollouts(paths, {TWIST: constant}, name="constant") == RelabelReport(3, 0)
    relabel_rollouts(paths, {TWIST: constant})  # twice: the first label is still the one kept
    for path, old in zip(paths, before):
        ep = Episode.open(path)
        extra = ep.outcome["extra"]
        np.testing.assert_allclose(extra["expert_goal_correction"], 0.05)
        np.testing.assert_allclose(extra["previous_expert_goal_correction"], old)
        np.testing.assert_allclose(step_arrays(ep).goal_corrections()[-1], 0.05)  # training reads it
        assert ep.outcome["success"] == read_metadata(rollouts / "twist" / path.name)["outcome"]["success"]


def test_handsdk_relabel_reports_and_refuses_missing_folders(rollouts: Path, tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    copy = tmp_path / "rollouts"
    shutil.copytree(rollouts, copy)
    assert main(["relabel", "--expert", "pretrained-map", str(copy)]) == 0
    assert "relabelled 3 rollouts" in capsys.readouterr().out
    assert main(["relabel", "--expert", "pretrained-map", str(tmp_path / "nowhere")]) == 2
    assert "no such folder" in capsys.readouterr().err


def test_rollouts_aimed_at_a_corner_start_inside_its_square(tmp_path: Path) -> None:
    assert main(["rollouts", "--learner", "pretrained:twist_push", "--out", str(tmp_path), "--tasks", "push",
                 "--trials", "2", "--offset-mm", "1", "--centre-mm", "-3", "-2", "--seed", "5", "--quiet"]) == 0
    for ep in open_episodes(tmp_path / "push"):
        x, y, _ = ep.attrs["stage_offset"]
        assert -0.004 <= x <= -0.002 and -0.003 <= y <= -0.001


@settings(max_examples=25, deadline=None)
@given(held=st.integers(min_value=0, max_value=200))
def test_a_dropped_rollout_ends_where_its_grasp_was_lost(held: int) -> None:
    n = 300
    tactile = np.zeros((n, 2, 24, 3))
    tactile[:held, :, :, 2] = 0.02  # 0.48 N per pad while held
    tactile[held:, 0, :, 2] = 0.002  # then the index pad reads noise (0.05 N): the object is gone
    tactile[:, 1, :, 2] = 0.02
    arrays = StepArrays(np.zeros((n, 8)), np.zeros((n, 12)), tactile, np.ones((n, 1)), None, 0, "x.h5",  # type: ignore[arg-type]
                        expert_goal=np.zeros(8), dropped=True)
    cut = arrays.until_grasp_lost()
    # kept: up to the last step both pads still held it (step 0 when none did), and the margin
    assert len(cut) == max(held, 1) + GRASP_LOST_MARGIN
    np.testing.assert_array_equal(cut.tactile, tactile[: len(cut)])
    # a rollout that kept the object, or a demonstration, is read whole
    assert len(dataclasses.replace(arrays, dropped=False).until_grasp_lost()) == n
    assert len(dataclasses.replace(arrays, expert_goal=None).until_grasp_lost()) == n


def test_training_can_cut_dropped_rollouts(rollouts: Path, tmp_path: Path) -> None:
    copy = tmp_path / "r"
    shutil.copytree(rollouts, copy)
    first = episode_paths(copy / "twist")[0]
    outcome = read_metadata(first)["outcome"]
    update_metadata(first, outcome={**outcome, "dropped": True})
    whole = SequenceDataset([first], joint_target="correction")
    cut = SequenceDataset([first], joint_target="correction", cut_lost_grasps=True)
    # marked dropped, but its taxels held the object to the end: the cut follows the sensors
    assert whole.arrays[0].dropped and len(cut.arrays[0]) == len(whole.arrays[0])
    assert main(["train", "--data", str(copy), "--init", "pretrained:twist_push", "--epochs", "1", "--max-steps", "60",
                 "--val-fraction", "0", "--cut-lost-grasps", "--out", str(tmp_path / "t"), "--quiet"]) == 0
    assert "cut where their grasp was lost" in read_card(tmp_path / "t" / "seed002-III").data.notes


def test_with_encoder_error_each_label_allows_for_the_trials_hidden_offsets(tmp_path: Path) -> None:
    expert = load_correction_maps(shipped_map())[0][PUSH]
    assert main(["rollouts", "--learner", "pretrained:twist_push", "--out", str(tmp_path), "--tasks", "push",
                 "--trials", "2", "--seed", "5", "--encoder-error", "0.02", "--quiet"]) == 0
    paths = episode_paths(tmp_path / "push")
    for path in paths:
        ep = Episode.open(path)
        extra = ep.outcome["extra"]
        offset = np.asarray(ep.attrs["stage_offset"], dtype=float)
        drawn = np.asarray(extra["encoder_offsets"])
        assert extra["encoder_error"] == 0.02 and np.abs(drawn).max() <= 0.02 and np.abs(drawn).max() > 0
        # the links must end where the map says; they sit `drawn` off what is commanded
        np.testing.assert_allclose(extra["expert_goal_correction"],
                                   expert((offset[0], offset[1], 0.04)) - drawn[ACTIVE])
    relabel_rollouts(paths, {PUSH: expert})  # relabelling allows for them the same way
    for path in paths:
        extra = Episode.open(path).outcome["extra"]
        np.testing.assert_allclose(extra["expert_goal_correction"], extra["previous_expert_goal_correction"])
