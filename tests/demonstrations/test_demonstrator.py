"""The adaptive demonstrator and ``handsdk collect`` on the MuJoCo rig."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from handsdk.config import seed_rig_config
from handsdk.demonstrations.collect import collect, write_reports
from handsdk.demonstrations.demonstrator import (
    GRIP_KEY,
    AdaptiveDemonstrator,
    ContactServo,
    ServoGains,
    ServoReference,
    contact_error,
)
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks import Outcome, rejudge, run_episode, trial_rig_config
from handsdk.skills.base import PUSH, TWIST
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")
# Towards the base of both pads: plain interpolation ends 3.3 mm off the push's final contacts.
OFF_CENTRE = (-0.005, 0.0, 0.0)


@pytest.fixture(scope="module")
def rig() -> Rig:
    with Rig.from_config(seed_rig_config(seed=0)) as r:
        yield r


def test_demonstrator_succeeds_where_interpolation_ends_off_the_contacts(rig: Rig) -> None:
    plain = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, PUSH, OFF_CENTRE)
    assert not plain.success and not plain.dropped and not plain.contacts_reached

    demonstrator = AdaptiveDemonstrator(POSTURES)
    demo = demonstrator.demonstrate(rig, PUSH, OFF_CENTRE)
    assert demo.outcome.success, demo.outcome.reason
    assert 1 < demo.tries <= demonstrator.tries
    # It adapted the goal: the index/thumb joints differ from the nominal goal, the rest do not.
    change = demo.goal - POSTURES.goal(PUSH)
    assert np.abs(change[[0, 1, 2, 3, 12, 13, 14, 15]]).max() > 0.05
    assert np.abs(change[4:12]).max() == 0.0
    # The simulation is deterministic, so the found motion can be run again to record it.
    again = demonstrator.replay(rig, PUSH, OFF_CENTRE, demo)
    assert again.success
    np.testing.assert_allclose(np.array(again.final_contacts), np.array(demo.outcome.final_contacts), atol=1e-6)


def test_a_warm_start_that_already_reaches_the_aim_takes_one_try(rig: Rig) -> None:
    found = AdaptiveDemonstrator(POSTURES).demonstrate(rig, PUSH, OFF_CENTRE)
    reached = max(found.outcome.contact_errors)
    warm = AdaptiveDemonstrator(POSTURES, aim=reached + 1e-4).demonstrate(rig, PUSH, OFF_CENTRE, warm_start=found.goal)
    assert warm.outcome.success and warm.tries == 1


def test_it_keeps_correcting_past_success_towards_the_aim(rig: Rig) -> None:
    loose = AdaptiveDemonstrator(POSTURES, aim=0.0025).demonstrate(rig, PUSH, OFF_CENTRE)
    tight = AdaptiveDemonstrator(POSTURES, aim=0.0005).demonstrate(rig, PUSH, OFF_CENTRE)
    assert loose.outcome.success and tight.outcome.success
    assert tight.tries > loose.tries
    assert max(tight.outcome.contact_errors) < max(loose.outcome.contact_errors)


def test_near_the_edge_of_the_grasp_a_step_cut_back_stays_cut_back(rig: Rig) -> None:
    # Towards the pads' base the twist holds only small corrections: the full step and its first
    # halves drop the object. Re-growing the step after each drop (and clipping joints one by
    # one, which turns it) never got there in 8 tries; a trust radius does.
    edge = (-0.0045, 0.0, 0.0)
    plain = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, TWIST, edge)
    assert not plain.success and not plain.dropped
    demo = AdaptiveDemonstrator(POSTURES).demonstrate(rig, TWIST, edge)
    assert demo.outcome.success, demo.outcome.reason


def test_squeezing_while_correcting_brings_back_a_twist_from_the_pads_base(rig: Rig) -> None:
    # The twist loosens the pinch as it rolls; from -3.3 mm every step that moves the contacts
    # further back drops the object unless it also squeezes (the grip row). Without it the
    # demonstrator stops short of its 0.7 mm aim.
    offset = (-0.0033, -0.0001, 0.0)
    contacts_only = AdaptiveDemonstrator(POSTURES, grip_floor=0.0, tries=6).demonstrate(rig, TWIST, offset)
    squeezing = AdaptiveDemonstrator(POSTURES, tries=6).demonstrate(rig, TWIST, offset)
    assert squeezing.outcome.success, squeezing.outcome.reason
    assert max(squeezing.outcome.contact_errors) <= 0.0007 < max(contacts_only.outcome.contact_errors)
    assert squeezing.outcome.extra[GRIP_KEY] > contacts_only.outcome.extra[GRIP_KEY]


def test_contact_error_is_none_when_dropped() -> None:
    dropped = Outcome(task=PUSH, offset=(0, 0, 0), success=False, dropped=True, posture_reached=True,
                      contacts_reached=False, posture_error=0.0, contact_errors=(np.inf, np.inf),
                      final_contacts=(None, None), steps=1, controller="x", reason="dropped")
    assert contact_error(dropped, POSTURES.final_contact(PUSH)) is None


@pytest.mark.parametrize("demonstrator", ["adaptive", "servo"])
def test_collect_keeps_only_successful_trials(tmp_path: Path, demonstrator: str) -> None:
    obj = ObjectConfig(shape="sphere", size=0.04)
    report = collect(tmp_path, POSTURES, "push", obj, trials=2, half_width=0.005, seed=3, progress=False,
                     demonstrator=demonstrator)
    files = sorted(tmp_path.glob("*.h5"))
    assert report.kept == len(files) == 2
    assert report.tries >= report.attempts >= 2
    for path in files:
        with h5py.File(path, "r") as f:
            assert f.attrs["controller"] == demonstrator
            assert json.loads(f.attrs["outcome"])["success"] is True
            assert np.max(np.abs(json.loads(f.attrs["stage_offset"]))) <= 0.005


def test_reports_of_runs_into_one_folder_add_up(tmp_path: Path) -> None:
    # A collection split across cores runs one task per process into the same folder.
    path = tmp_path / "collection.json"
    write_reports(path, [{"task": "twist", "object": "sphere_40", "kept": 3}])
    write_reports(path, [{"task": "push", "object": "sphere_40", "kept": 4}])
    write_reports(path, [{"task": "twist", "object": "sphere_40", "kept": 5}])  # a rerun replaces its own
    assert sorted((r["task"], r["kept"]) for r in json.loads(path.read_text())) == [("push", 4), ("twist", 5)]
    path.write_text("not json")
    write_reports(path, [{"task": "push", "object": "sphere_40", "kept": 1}])
    assert json.loads(path.read_text()) == [{"task": "push", "object": "sphere_40", "kept": 1}]


def test_collect_rejects_an_unknown_demonstrator(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="demonstrator"):
        collect(tmp_path, POSTURES, "push", ObjectConfig(shape="sphere", size=0.04), demonstrator="human")


def test_learned_demonstrator_records_a_controllers_successes_as_demonstrations(tmp_path: Path) -> None:
    from handsdk.data.episode import Episode
    from handsdk.data.features import step_arrays
    from handsdk.models.policy import ControllerPolicy

    obj = ObjectConfig(shape="sphere", size=0.04)
    report = collect(tmp_path, POSTURES, "push", obj, trials=2, half_width=0.005, seed=3, progress=False,
                     demonstrator="learned", learner=ControllerPolicy.pretrained("twist_push"))
    files = sorted(tmp_path.glob("*.h5"))
    assert report.kept == len(files) == 2 and report.attempts >= 2
    for path in files:
        episode = Episode.open(path)
        assert episode.attrs["controller"] == "learned" and episode.outcome["success"] is True
        # the correction targets a fine-tune learns are the controller's own corrections
        corrections = step_arrays(episode).corrections()
        assert np.all(np.isfinite(corrections)) and np.abs(corrections).max() > 1e-3


def test_collect_wants_a_learner_exactly_for_the_learned_demonstrator(tmp_path: Path) -> None:
    from handsdk.models.policy import ControllerPolicy

    obj = ObjectConfig(shape="sphere", size=0.04)
    with pytest.raises(ValueError, match="learner"):
        collect(tmp_path, POSTURES, "push", obj, demonstrator="learned")
    with pytest.raises(ValueError, match="learner"):
        collect(tmp_path, POSTURES, "push", obj, learner=ControllerPolicy.pretrained("twist_push"))


@pytest.fixture(scope="module")
def twist_reference(rig: Rig) -> ServoReference:
    return ServoReference.measure(rig, POSTURES, TWIST)


def test_servo_reference_follows_the_centred_trial(twist_reference: ServoReference) -> None:
    n = twist_reference.contacts.shape[0]
    assert twist_reference.contacts.shape == (n, 4) and twist_reference.grip.shape == (n,)
    assert n == pytest.approx((POSTURES.duration + 0.5) / 0.01, abs=2)
    assert np.all(twist_reference.grip > 0.1)  # the centred twist holds the object throughout
    assert twist_reference.sensitivity.shape == (4, 8)


def test_contact_servo_recovers_an_offset_plain_interpolation_does_not(rig: Rig, twist_reference: ServoReference) -> None:
    offset = (0.005, 0.0, 0.0)  # towards the tips: interpolation ends 3 mm off
    plain = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, TWIST, offset)
    assert not plain.success
    servo = ContactServo.for_rig(rig, POSTURES, TWIST, reference=twist_reference)
    outcome = run_episode(rig, servo, POSTURES, TWIST, offset)
    assert rejudge(outcome, "contacts").success, outcome.reason
    assert outcome.posture_error > 0.1  # it got there by correcting the joints
    # ... onto thumb_3's limit, which the full judge (issue 39) does not pass
    assert not outcome.success and outcome.reason.startswith("thumb_3")


def test_without_the_grip_guard_the_servo_winds_up_and_drops(rig: Rig, twist_reference: ServoReference) -> None:
    offset = (0.0, 0.005, 0.0)  # sideways: correcting it at full gain opens the pinch
    guarded = ContactServo.for_rig(rig, POSTURES, TWIST, reference=twist_reference)
    unguarded = ContactServo.for_rig(rig, POSTURES, TWIST, ServoGains(grip_fraction=0.0), twist_reference)
    assert run_episode(rig, guarded, POSTURES, TWIST, offset).success
    assert run_episode(rig, unguarded, POSTURES, TWIST, offset).dropped


def test_the_fitted_goal_extrapolates_an_affine_trend_of_earlier_successes() -> None:
    from handsdk.demonstrations.collect import MIN_FIT, fitted_goal
    from handsdk.demonstrations.demonstrator import Demonstration

    rng = np.random.default_rng(0)
    slope = rng.normal(size=(2, 16))
    dummy = Outcome(task=PUSH, offset=(0, 0, 0), success=True, dropped=False, posture_reached=True,
                    contacts_reached=True, posture_error=0.0, contact_errors=(0.0, 0.0),
                    final_contacts=((0.0, 0.0), (0.0, 0.0)), steps=1, controller="adaptive")
    found = []
    for _ in range(MIN_FIT):
        offset = np.array([*rng.uniform(-0.005, 0.005, 2), 0.0])
        found.append((offset, Demonstration(POSTURES.goal(PUSH) + offset[:2] @ slope, dummy, 1)))
    corner = np.array([-0.0075, -0.0075, 0.0])  # outside every earlier offset
    np.testing.assert_allclose(fitted_goal(found, corner), POSTURES.goal(PUSH) + corner[:2] @ slope, atol=1e-9)
    assert fitted_goal(found[:-1], corner) is None


def test_collect_keeps_the_postures_it_designed_for_correction_training(tmp_path: Path) -> None:
    from handsdk.cli import main
    from handsdk.data.datasets import SequenceDataset
    from handsdk.data.episode import episode_paths
    from handsdk.training.episodes import episode_tasks

    out = tmp_path / "collect"
    assert main(["collect", "--out", str(out), "--tasks", "push", "translate", "--trials", "1", "--object", "sphere_45",
                 "--demonstrator", "interpolation", "--quiet"]) == 0
    assert (out / "postures" / "sphere_45.json").exists()
    assert (out / "postures" / "sphere_45_translate.json").exists()
    paths = episode_paths(out, include_partial=False)
    assert episode_tasks(paths) == ["push x1", "translate x1"]
    dataset = SequenceDataset(paths, joint_target="correction")
    for item in (dataset[0], dataset[1]):
        n = int(item["mask"].sum())
        # Plain interpolation's correction to itself is nothing, on either motion's postures.
        corrections = dataset.normalizer.denormalise("correction", item["next_joints"][:n].numpy())
        assert np.abs(corrections).max() < 1e-6


def test_collect_with_a_guarded_close_corrects_the_motion_from_the_start_it_reached(tmp_path: Path) -> None:
    from handsdk.cli import main
    from handsdk.data.datasets import SequenceDataset
    from handsdk.data.episode import open_episodes
    from handsdk.data.features import REACHED_START
    from handsdk.hands.allegro import CLOSING_JOINTS
    from handsdk.skills.postures import load_postures

    # at x = -7.5 mm the solved start presses neither pad: the close flexes on (item 19)
    assert main(["collect", "--out", str(tmp_path), "--tasks", "push", "--trials", "1", "--offset-mm", "0.1",
                 "--centre-mm", "-7.5", "0", "--demonstrator", "interpolation", "--keep-failures",
                 "--grasp-force", "0.05", "--quiet"]) == 0
    episode = next(iter(open_episodes(tmp_path / "push")))  # failures kept: every attempt's episode
    reached = np.array(episode.outcome["extra"][REACHED_START])
    assert np.all(reached[list(CLOSING_JOINTS)] > load_postures("sphere_40").start[list(CLOSING_JOINTS)])
    dataset = SequenceDataset([episode.path], joint_target="correction")
    n = int(dataset[0]["mask"].sum())
    # interpolation from the start reached corrects itself by nothing
    corrections = dataset.normalizer.denormalise("correction", dataset[0]["next_joints"][:n].numpy())
    assert np.abs(corrections).max() < 1e-6


@pytest.mark.parametrize("args", [["--grasp-force", "-1"], ["--demonstrator", "learned"], ["--learner", "pretrained:twist_push"],
                                  ["--demonstrator", "learned", "--learner", "pretrained:no_such_weights"]])
def test_collect_command_exits_2_on_a_learner_it_cannot_use(tmp_path: Path, args: list[str],
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    from handsdk.cli import main

    try:
        code = main(["collect", "--out", str(tmp_path / "x"), "--quiet", *args])
    except SystemExit as exit_info:  # an option refused while parsing
        code = exit_info.code  # type: ignore[assignment]
    assert code == 2
    assert "handsdk collect:" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_collect_aimed_at_a_corner_starts_inside_its_square(tmp_path: Path) -> None:
    from handsdk.cli import main
    from handsdk.data.episode import open_episodes

    assert main(["collect", "--out", str(tmp_path), "--tasks", "push", "--trials", "2", "--offset-mm", "1",
                 "--centre-mm", "2", "-3", "--demonstrator", "interpolation", "--keep-failures", "--quiet"]) == 0
    episodes = list(open_episodes(tmp_path / "push"))
    assert episodes
    for ep in episodes:
        x, y, _ = ep.attrs["stage_offset"]
        assert 0.001 <= x <= 0.003 and -0.004 <= y <= -0.002


def test_collect_refuses_a_task_the_objects_postures_lack(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from handsdk.cli import main

    # the cube does not roll: its designed postures have a push goal and no twist goal
    assert main(["collect", "--out", str(tmp_path / "x"), "--tasks", "push", "twist", "--trials", "1",
                 "--object", "cube_40", "--quiet"]) == 2
    assert "have goals at task parameters [1.0] only, not 'twist'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # nothing collected, no postures kept


def test_with_encoder_error_the_demonstrator_models_the_nominal_hand_and_still_collects(tmp_path: Path) -> None:
    sensitivities = []
    for error in (0.0, 0.05):  # 0.05 rad drops some placements; the model is the nominal hand's all the same
        with Rig.from_config(trial_rig_config(0, ObjectConfig(), error)) as r:
            sensitivities.append(AdaptiveDemonstrator(POSTURES).sensitivity(r, PUSH))
    np.testing.assert_array_equal(sensitivities[0], sensitivities[1])
    report = collect(tmp_path, POSTURES, "push", ObjectConfig(), trials=2, seed=3, progress=False, encoder_error=0.02)
    assert report.kept == 2
    for path in sorted(tmp_path.glob("*.h5")):
        with h5py.File(path, "r") as f:
            outcome = json.loads(f.attrs["outcome"])
            assert outcome["success"] is True and outcome["extra"]["encoder_error"] == 0.02
