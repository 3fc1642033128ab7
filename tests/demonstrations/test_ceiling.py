"""The ceiling of cloning: the demonstrations' corrections looked up at the true offset."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from handsdk.cli import main
from handsdk.config import seed_rig_config
from handsdk.data.episode import open_episodes
from handsdk.demonstrations.ceiling import ceiling_outcomes
from handsdk.demonstrations.collect import collect
from handsdk.evaluation.protocols import EvalConfig, evaluate, resolve_controllers
from handsdk.interfaces.errors import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.config import ObjectConfig
from handsdk.sim.tasks import rejudge, run_episode
from handsdk.skills.base import PUSH, TWIST
from handsdk.skills.correction_map import (
    CorrectionMap,
    CorrectionMapSkill,
    OffsetEstimator,
    episode_start_features,
    load_correction_maps,
    save_correction_maps,
)
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")
SPHERE = ObjectConfig(shape="sphere", size=0.04)


def _affine_map(neighbours: int = 4) -> CorrectionMap:
    axis = np.linspace(-0.005, 0.005, 5)
    places = np.array([(x, y, 0.04) for x in axis for y in axis])
    corrections = np.outer(places[:, 0], np.arange(1, 9)) * 10.0  # 10 rad/m times (1..8)
    return CorrectionMap(places, corrections, neighbours)


def test_at_a_demonstration_the_map_returns_its_correction() -> None:
    cmap = _affine_map()
    np.testing.assert_allclose(cmap((0.0025, -0.005, 0.04)), 0.025 * np.arange(1, 9), atol=1e-3)


def test_between_demonstrations_the_map_blends_the_nearest() -> None:
    cmap = _affine_map(neighbours=2)
    # halfway between x = 0 and x = 2.5 mm, both at the same distance: their mean
    np.testing.assert_allclose(cmap((0.00125, 0.0, 0.04)), 0.0125 * np.arange(1, 9), atol=1e-9)
    # nearer to one: between the two, closer to it
    near_zero = cmap((0.0005, 0.0, 0.04))[0]
    assert 0.0 < near_zero < 0.0125


def test_the_nearest_demonstrations_are_of_the_objects_size() -> None:
    # the same offsets with a 40 mm and a 50 mm object, corrections 0 and 1 rad
    places = np.array([(x, 0.0, s) for s in (0.04, 0.05) for x in (-0.005, 0.0, 0.005)])
    corrections = np.repeat([[0.0], [1.0]], 3, axis=0) * np.ones((6, 8))
    cmap = CorrectionMap(places, corrections, neighbours=2)
    assert cmap((0.004, 0.0, 0.04))[0] == pytest.approx(0.0)  # 40 mm neighbours, 1 mm away
    assert cmap((0.004, 0.0, 0.05))[0] == pytest.approx(1.0)
    assert 0.0 < cmap((0.0, 0.0, 0.045))[0] < 1.0  # between the sizes: a blend of both


def test_far_from_every_demonstration_the_map_does_not_correct(caplog: pytest.LogCaptureFixture) -> None:
    cmap = _affine_map()
    assert cmap.covers((0.005, 0.0, 0.04)) and not cmap.covers((0.005, 0.0, 0.06))
    np.testing.assert_array_equal(cmap((0.06, 0.1, 0.04)), np.zeros(8))
    skill = CorrectionMapSkill(POSTURES, {PUSH: cmap}, lambda obs: (0.0, 0.0, 0.06))
    with Rig.from_config(seed_rig_config(seed=0)) as rig, caplog.at_level("WARNING"):
        skill.reset(rig.observe(), "push")
    np.testing.assert_array_equal(skill.postures.goal(PUSH), POSTURES.goal(PUSH))
    assert "plain interpolation" in caplog.text


def test_a_map_needs_demonstrations() -> None:
    with pytest.raises(ValueError):
        CorrectionMap(np.zeros((0, 3)), np.zeros((0, 8)))
    with pytest.raises(ValueError):
        CorrectionMap(np.zeros((3, 2)), np.zeros((3, 8)))  # no sizes
    with pytest.raises(ValueError):
        CorrectionMap(np.zeros((3, 3)), np.zeros((3, 8)), neighbours=0)


def test_no_demonstrations_of_the_task_is_a_configuration_error(tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError, match="handsdk collect"):
        CorrectionMap.from_episodes([tmp_path], "twist")
    assert main(["ceiling", "--data", str(tmp_path), "--tasks", "twist"]) == 2


@pytest.fixture(scope="module")
def push_demo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three adaptive push demonstrations from different offsets."""
    folder = tmp_path_factory.mktemp("demos")
    collect(folder, POSTURES, "push", SPHERE, trials=3, half_width=0.005, seed=3, progress=False)
    return folder


def test_the_recorded_correction_works_again_at_its_offset(push_demo: Path) -> None:
    cmap = CorrectionMap.from_episodes([push_demo], "push", neighbours=1)
    assert len(cmap.places) == 3 and np.all(cmap.places[:, 2] == 0.04)
    offset = np.array([*cmap.places[0][:2], 0.0])
    [outcome] = ceiling_outcomes(cmap, POSTURES, "push", [offset], SPHERE)
    # the demonstration was found for the contacts (the collect default); judged by them it works again
    assert rejudge(outcome, "contacts").success and outcome.controller == "demonstrations at the true offset", outcome.reason
    np.testing.assert_allclose(outcome.offset, offset)
    np.testing.assert_allclose(outcome.extra["located"], [*offset[:2], 0.04])
    # an error on the offset is where the correction is looked up, not where the object is
    [again] = ceiling_outcomes(cmap, POSTURES, "push", [offset], SPHERE, offset_error=0.002, seed=1)
    assert again.extra["offset_error"] == 0.002
    assert 0 < np.linalg.norm(np.subtract(again.extra["located"][:2], offset[:2])) < 0.01
    np.testing.assert_allclose(again.offset, offset)
    # ... while plain interpolation from there ends farther off (why the demonstration corrected)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        plain = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, "push", offset)
    assert max(plain.contact_errors) > max(outcome.contact_errors)


def test_the_command_prints_a_row_per_way_of_locating_and_writes_outcomes(
        push_demo: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ceiling.json"
    code = main(["ceiling", "--data", str(push_demo), "--tasks", "push", "--grid", "2.5",
                 "--offset-error-mm", "0", "--estimate", "--json", str(out)])
    assert code == 0
    table = capsys.readouterr().out
    assert "2.5 mm grid over +-2.5 mm" in table and "| offset error, mm | push |" in table
    records = json.loads(out.read_text())
    assert "| estimated from the sensors |" in table
    assert len(records) == 18 and {r["task_name"] for r in records} == {"push"}
    assert sorted({tuple(np.round(r["offset"][:2], 4)) for r in records})[0] == (-0.0025, -0.0025)


def test_the_command_runs_each_task_on_its_own_postures(
        push_demo: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    import handsdk.demonstrations.ceiling as ceiling

    used: dict[str, str] = {}

    def record(correction_map: CorrectionMap, postures: object, task: str, *args: object, **kwargs: object) -> list:
        used[task] = postures.name  # type: ignore[attr-defined]
        return []

    monkeypatch.setattr(CorrectionMap, "from_episodes", classmethod(lambda cls, sources, task, n=4: _affine_map()))
    monkeypatch.setattr(ceiling, "ceiling_outcomes", record)
    assert main(["ceiling", "--data", str(push_demo), "--tasks", "push", "translate", "--trials", "1"]) == 0
    assert used == {"push": "sphere_40", "translate": "sphere_40_translate"}
    capsys.readouterr()


def test_the_estimator_fits_the_first_steps_and_locates_from_observations(push_demo: Path) -> None:
    estimator = OffsetEstimator.fit([push_demo], ridge=1e-6)
    episodes = list(open_episodes(push_demo))
    truth = np.array([[*ep.attrs["stage_offset"][:2], 0.04] for ep in episodes])
    # three grasps, 164 features: nearly interpolated
    fitted = estimator.predict([episode_start_features(ep) for ep in episodes])
    np.testing.assert_allclose(fitted, truth, atol=1e-4)

    cmap = CorrectionMap.from_episodes([push_demo], "push")
    offsets = np.c_[truth[:, :2], np.zeros(3)]
    outcomes = ceiling_outcomes(cmap, POSTURES, "push", offsets, SPHERE, estimator=estimator)
    assert [o.controller for o in outcomes] == ["demonstrations at the estimated offset"] * 3
    for outcome, offset in zip(outcomes, offsets):
        # located from the rig's observation (other sensor noise than the recording), not told
        error = np.linalg.norm(np.subtract(outcome.extra["located"][:2], offset[:2]))
        assert 0 < error < 0.005 and outcome.extra["offset_error"] is None


def test_an_estimator_needs_episodes(tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError, match="no episodes"):
        OffsetEstimator.fit([tmp_path])


def test_a_saved_clone_loads_without_code_and_evaluates_on_its_tasks(push_demo: Path, tmp_path: Path) -> None:
    stem = tmp_path / "push_map"
    code = main(["ceiling", "--data", str(push_demo), "--tasks", "push", "--trials", "1", "--save", str(stem)])
    assert code == 0
    maps, estimator, card = load_correction_maps(stem)
    assert card["format"] == "handsdk-correction-map/1" and card["tasks"]["+1"]["demonstrations"] == 3
    assert card["tasks"]["+1"]["task"] == "push"
    assert maps[PUSH].objects == ("sphere_40",)
    fitted = CorrectionMap.from_episodes([push_demo], "push")
    np.testing.assert_array_equal(maps[PUSH].places, fitted.places)
    np.testing.assert_array_equal(estimator.weights, OffsetEstimator.fit([push_demo]).weights)

    [controller] = resolve_controllers([str(stem)])
    assert controller.runs("push") and not controller.runs("twist") and not controller.reads_task
    assert controller.trained_objects == ("sphere_40",)
    results = evaluate([controller], EvalConfig(tasks=(PUSH, TWIST), trials=1), quiet=True)
    assert [o.extra["task"] for o in results.outcomes] == [PUSH]
    assert any("not twist" in note for note in results.skipped)
    # a task it has no demonstrations of is refused by the skill too, not improvised
    skill = CorrectionMapSkill.from_file(stem, POSTURES)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        with pytest.raises(ConfigurationError, match="no demonstrations of task parameter -1"):
            skill.reset(rig.observe(), "twist")


def test_a_translate_map_runs_the_translate_only(tmp_path: Path) -> None:
    """Translate's parameter is 0, as is the twist-push midpoint's: the card keeps the name."""
    cmap = dataclasses.replace(_affine_map(), objects=("sphere_40",), task="translate")
    rng = np.random.default_rng(0)
    estimator = OffsetEstimator.from_arrays(rng.normal(size=(30, 4)), rng.normal(size=(30, 3)))
    stem = tmp_path / "translate_map"
    save_correction_maps(stem, {0.0: cmap}, estimator)
    maps, _, card = load_correction_maps(stem)
    assert card["tasks"]["+0"]["task"] == "translate" and maps[0.0].task == "translate"
    np.testing.assert_array_equal(maps[0.0].corrections, cmap.corrections)
    [controller] = resolve_controllers([str(stem)])
    assert controller.trained_tasks == ("translate",)
    assert controller.runs("translate") and not controller.runs(0.0) and not controller.runs("twist")


def test_a_card_of_another_kind_is_not_a_correction_map(tmp_path: Path) -> None:
    (tmp_path / "x.json").write_text('{"format": "handsdk-controller/1"}')
    with pytest.raises(ConfigurationError, match="not a handsdk-correction-map/1 card"):
        load_correction_maps(tmp_path / "x")


def test_the_shipped_map_loads_and_runs_both_tasks() -> None:
    skill = CorrectionMapSkill.pretrained()
    assert sorted(skill.correction_maps) == [TWIST, PUSH]
    for correction_map in skill.correction_maps.values():
        assert len(correction_map.places) >= 100 and correction_map.objects == ("sphere_40", "sphere_50")
    [controller] = resolve_controllers(["pretrained-map"])
    assert controller.label == "pretrained twist_push correction map"
    assert controller.runs("twist") and controller.runs("push") and not controller.runs("translate")
    # towards the base of both pads, where plain interpolation ends 3.3 mm off the push's contacts
    off_centre = (-0.005, 0.0, 0.0)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        plain = run_episode(rig, InterpolationSkill(POSTURES, period=rig.period), POSTURES, "push", off_centre)
        outcome = run_episode(rig, skill, POSTURES, "push", off_centre)
    assert not plain.success
    # the map reaches the push's contacts; the full judge (issue 39) fails it on the pads' arrangement
    assert rejudge(outcome, "contacts").success, outcome.reason
    assert not outcome.success and outcome.reason.startswith("pads turned")
    assert skill.located is not None
    assert np.linalg.norm(skill.located[:2] - np.array(off_centre[:2])) < 0.002
    assert abs(skill.located[2] - 0.04) < 0.002
