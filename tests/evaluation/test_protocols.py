from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from handsdk.cli import main
from handsdk.data.features import REACHED_START
from handsdk.evaluation import protocols
from handsdk.evaluation.protocols import (
    EvalConfig,
    SkillOptions,
    evaluate,
    grid_axis,
    plan,
    random_offsets,
    resolve_controllers,
)
from handsdk.evaluation.report import draw_grid, grid_summary, success_summary, write_report
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models import ModelCard, build, save_controller
from handsdk.models.card import DataSummary
from handsdk.sim.tasks import Outcome
from handsdk.skills.base import PUSH, TWIST
from handsdk.skills.grip_reflex import GRIP_FLOOR
from handsdk.skills.postures.cache import ObjectSpec, PostureCache
from handsdk.skills.postures.design import PostureDesignError

torch.set_num_threads(1)
TINY = {"conv_channels": (2, 2), "tactile_fc": (4, 4), "hidden": (4, 4), "lstm_size": 4}


def save_tiny(stem: Path, name: str = "seed002-III", **card_fields: object) -> Path:
    torch.manual_seed(0)
    net = build(name, **TINY)
    save_controller(stem, net, ModelCard.for_model(name, net, **card_fields))
    return stem


def test_object_names() -> None:
    assert ObjectSpec.parse("Egg:45") == ObjectSpec("egg", 0.045)
    assert ObjectSpec.parse("cube_30").config().size == pytest.approx(0.03)
    for bad in ("sphere", "ball_40", "sphere_90"):
        with pytest.raises(ConfigurationError):
            ObjectSpec.parse(bad)
    assert protocols.object_label("sphere 40 mm x30") == "sphere_40"


def test_offsets_are_seeded_and_inside_the_square() -> None:
    a = random_offsets(50, 0.005, seed=3)
    np.testing.assert_array_equal(a, random_offsets(50, 0.005, seed=3))
    assert np.all(np.abs(a[:, :2]) <= 0.005) and np.all(a[:, 2] == 0)
    assert not np.allclose(a, random_offsets(50, 0.005, seed=4))
    corner = random_offsets(50, 0.00125, seed=3, centre=(-0.00375, -0.00375))
    assert np.all((corner[:, :2] >= -0.005) & (corner[:, :2] <= -0.0025))
    config = EvalConfig(half_width=0.00125, centre=(-0.00375, -0.00375))
    assert all(config.in_square(o) for o in corner) and not config.in_square((0.0, 0.0))
    assert config.square == "+-1.25 mm about (-3.75, -3.75) mm" and EvalConfig().square == "+-5.00 mm"
    np.testing.assert_allclose(grid_axis(0.0075), [-7.5e-3, -5e-3, -2.5e-3, 0, 2.5e-3, 5e-3, 7.5e-3])
    assert len(grid_axis(0.006)) == 5


def test_plan_pairs_offsets_and_skips_what_a_controller_cannot_run(tmp_path: Path) -> None:
    interp = protocols.interpolation_controller()
    push_only = protocols.learned_controller(save_tiny(tmp_path / "ii", "seed002-II", data=DataSummary(tasks=["push"])))
    config = EvalConfig(trials=3, grid_half_width=0.0025, grid_repeats=2, sweep=(-1.0, 1.0), sweep_trials=2)
    trials, skipped = plan(config, [interp, push_only])
    by = {(t.protocol, t.controller, t.task) for t in trials}
    assert ("success", "ii", PUSH) in by and ("success", "ii", TWIST) not in by
    assert not any(t.protocol == "sweep" and t.controller == "ii" for t in trials)
    assert any("not twist" in s for s in skipped) and any("no sweep" in s for s in skipped)
    offsets = {c: [t.offset for t in trials if t.protocol == "success" and t.controller == c and t.task == PUSH]
               for c in ("interpolation", "ii")}
    assert offsets["interpolation"] == offsets["ii"]  # paired comparison
    grid = [t for t in trials if t.protocol == "grid" and t.controller == "interpolation" and t.task == TWIST]
    assert len(grid) == 9 * 2 and len({t.seed for t in grid}) == 2


def test_translate_runs_on_controllers_trained_on_it_or_on_nothing_named(tmp_path: Path) -> None:
    interp = protocols.interpolation_controller()
    translate = protocols.learned_controller(
        save_tiny(tmp_path / "t", "seed002-II", data=DataSummary(tasks=["translate x3"])))
    twist_push = protocols.learned_controller(save_tiny(tmp_path / "tp", data=DataSummary(tasks=["twist", "push"])))
    config = EvalConfig.model_validate({"tasks": ["twist", "translate", 0.5], "trials": 1})
    assert config.tasks == (TWIST, "translate", 0.5)
    ran = {(t.controller, t.task) for t in plan(config, [interp, translate, twist_push])[0]}
    assert ran == {("interpolation", TWIST), ("interpolation", "translate"), ("interpolation", 0.5),
                   ("t", "translate"), ("tp", TWIST), ("tp", 0.5)}
    with pytest.raises(ValueError, match="unknown task 'roll'"):
        EvalConfig.model_validate({"tasks": ["roll"]})


def test_controllers_from_names_files_and_folders(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from handsdk.models import card as card_module

    save_tiny(tmp_path / "nets" / "seed002-III")
    save_tiny(tmp_path / "nets" / "seed002-I")
    labels = [c.label for c in resolve_controllers(["interpolation", str(tmp_path / "nets")])]
    assert labels == ["interpolation", "seed002-I", "seed002-III"]
    # one stem in two folders: numbered apart, and the baseline keeps its name (--baseline-from)
    save_tiny(tmp_path / "other" / "seed002-III")
    labels = [c.label for c in resolve_controllers(["interpolation", str(tmp_path / "nets" / "seed002-III"),
                                                    str(tmp_path / "other" / "seed002-III")])]
    assert labels == ["interpolation", "seed002-III #1", "seed002-III #2"]
    with pytest.raises(ConfigurationError, match="no \\*.safetensors"):
        resolve_controllers([str(tmp_path)])
    monkeypatch.setattr(card_module, "_weights_folder", lambda: tmp_path / "none")
    with pytest.raises(ConfigurationError, match="handsdk train"):
        resolve_controllers(["pretrained"])
    monkeypatch.setattr(card_module, "_weights_folder", lambda: tmp_path / "nets")
    assert [c.label for c in resolve_controllers(["pretrained"])] == [
        "pretrained seed002-I (seed002-III)", "pretrained seed002-III (seed002-III)"]  # every shipped one
    assert [c.label for c in resolve_controllers(["pretrained:seed002-I"])] == ["pretrained seed002-I (seed002-III)"]
    with pytest.raises(ConfigurationError, match="seed002-III"):  # the message lists what ships
        resolve_controllers(["pretrained:roll"])


def test_posture_cache_designs_once_and_reuses_the_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from handsdk.skills.postures import cache
    from handsdk.skills.postures import design as posture_design

    assert PostureCache().get(ObjectSpec("sphere", 0.04)).name == "sphere_40"  # shipped
    assert PostureCache().get(ObjectSpec("sphere", 0.04), "translate").name == "sphere_40_translate"
    calls = []
    real = posture_design.design

    def counted(obj, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(obj)
        return real(obj, **kwargs)

    monkeypatch.setattr(cache, "design", counted)
    first = PostureCache(tmp_path).get(ObjectSpec("sphere", 0.03))
    cached = tmp_path / f"sphere_30.v{posture_design.DESIGN_VERSION}.json"
    assert cached.exists() and len(calls) == 1
    again = PostureCache(tmp_path).get(ObjectSpec("sphere", 0.03))
    assert len(calls) == 1
    np.testing.assert_allclose(again.goal(TWIST), first.goal(TWIST))
    # A design of another version is not reused.
    cached.rename(tmp_path / "sphere_30.v1.json")
    PostureCache(tmp_path).get(ObjectSpec("sphere", 0.03))
    assert len(calls) == 2
    translate = PostureCache(tmp_path).get(ObjectSpec("sphere", 0.03), "translate")
    assert translate.translate and list(translate.goals) == [0.0] and len(calls) == 3
    assert (tmp_path / f"sphere_30_translate.v{posture_design.DESIGN_VERSION}.json").exists()


def test_a_posture_cache_presses_every_postures_that_sets_no_force_of_its_own(tmp_path: Path) -> None:
    from handsdk.cli._options import newtons_or_off
    from handsdk.skills.grasp import GRASP_FORCE
    from handsdk.skills.postures import load_postures

    sphere = ObjectSpec("sphere", 0.04)
    shipped = load_postures("sphere_40")
    for task in (TWIST, "translate"):  # by default each pad is pressed to GRASP_FORCE; nothing else changes
        served = PostureCache().get(sphere, task)
        assert served.grasp_force == GRASP_FORCE
        assert dataclasses.replace(served, grasp_force=None).digest() == PostureCache(grasp_force=None).get(
            sphere, task).digest()
    assert PostureCache(grasp_force=None).get(sphere).digest() == shipped.digest()  # as solved
    assert PostureCache(grasp_force=0.3).get(sphere).grasp_force == 0.3
    # a file's own force is kept; postures it does not name get the cache's
    dataclasses.replace(shipped, grasp_force=0.2).save(tmp_path / "file.json")
    for force in (GRASP_FORCE, None, 0.3):
        own = PostureCache(files=[tmp_path / "file.json"], grasp_force=force)
        assert own.get(sphere).grasp_force == 0.2 and own.get(sphere, "translate").grasp_force == force
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ConfigurationError, match="grasp force"):
            PostureCache(grasp_force=bad)
    # the command line's N: 0 turns the close off, a negative or unreadable one is refused (exit 2)
    assert newtons_or_off("0") is None and newtons_or_off("0.05") == 0.05
    for text in ("-1", "nan", "inf", "firm"):
        with pytest.raises(argparse.ArgumentTypeError, match="newtons"):
            newtons_or_off(text)
    for flag in ("--grasp-force", "--grip-reflex"):
        with pytest.raises(SystemExit) as exit_:
            main(["eval", flag, "-1", "--trials", "1", "--quiet", "--out", str(tmp_path / "x")])
        assert exit_.value.code == 2


def test_protocols_run_end_to_end_and_write_their_files(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    learned = protocols.learned_controller(save_tiny(tmp_path / "net"))
    config = EvalConfig(tasks=(TWIST,), objects=("sphere_40", "cube_30"), trials=1, grid_half_width=0.0025,
                        grid_repeats=1, sweep=(-1.0, 1.0), sweep_trials=1)
    real_get = PostureCache.get

    def no_cube(self, obj, task=TWIST):  # type: ignore[no-untyped-def]
        if obj.shape == "cube":
            raise PostureDesignError("the centred reference trial of task -1.0 dropped the object")
        return real_get(self, obj, task)

    monkeypatch.setattr(PostureCache, "get", no_cube)
    seen = []
    results = evaluate([protocols.interpolation_controller(), learned], config, quiet=True, on_outcome=seen.append)
    # each controller: 1 success (the cube has no postures) + 9 grid + 2 sweep
    assert len(seen) == len(results.outcomes) == 12 + 12
    assert any("cube_30: no postures" in s for s in results.skipped)
    centre = results.select("grid", controller="interpolation", task=TWIST)
    assert len(centre) == 9 and all(o.extra["object"] == "sphere_40" for o in centre)
    # closed with the default grasp force: each outcome keeps the start the close reached
    assert all(len(o.extra[REACHED_START]) == 16 for o in results.outcomes)
    assert any(o.success for o in centre)  # interpolation control succeeds near the centre

    files = write_report(results, tmp_path / "out")
    names = {p.name for p in files}
    assert {"report.md", "results.json", "outcomes.jsonl", "grid_interpolation_twist.png", "grid_net_twist.png"} <= names
    data = json.loads((tmp_path / "out" / "results.json").read_text())
    assert {r["controller"] for r in data["success"]} == {"interpolation", "net"}
    assert len(data["grid"][0]["successes"]) == 3 and data["sweep"][0]["task"] == -1.0
    assert len((tmp_path / "out" / "outcomes.jsonl").read_text().splitlines()) == len(results.outcomes)
    report = (tmp_path / "out" / "report.md").read_text()
    assert "## Success rate" in report and "## Task-parameter sweep" in report and "seed 002 CNN-LSTM" in report
    # the grasp the trials closed with, in both files
    assert "pressing each pad on to 0.05 N" in report and "0.1 N grip reflex" in report
    assert data["grasp_force_n"] == 0.05
    image = cv2.imread(str(tmp_path / "out" / "grid_interpolation_twist.png"))
    assert image is not None and image.shape[2] == 3
    assert success_summary(results)[0]["trials"] == 1 and grid_summary(results)[0]["positions"] == 9


def test_heat_map_marks_the_all_success_cells_red() -> None:
    counts = np.array([[0, 3], [1, 3]])
    image = draw_grid(counts, [-2.5, 0.0], 3, "t", cell=40)
    left, top = 64, 44
    red_cell = image[top + 20, left + 40 + 20]  # row 0 on screen is +y: counts[1, 1] = 3
    grey_cell = image[top + 40 + 5, left + 5]  # counts[0, 0] = 0
    assert red_cell[2] > 200 and red_cell[0] < 80
    assert np.all(grey_cell > 200)


def test_cli(tmp_path: Path) -> None:
    out = tmp_path / "eval"
    rc = main(["eval", "--controller", "interpolation", "--tasks", "push", "--trials", "1", "--out", str(out),
               "--postures-cache", str(tmp_path / "cache"), "--quiet"])
    assert rc == 0 and (out / "report.md").exists()
    assert json.loads((out / "results.json").read_text())["success"][0]["task_name"] == "push"
    rc = main(["eval", "--controller", "interpolation", "--tasks", "push", "--trials", "1", "--out", str(out),
               "--half-width", "1", "--centre-mm", "-3", "-3", "--postures-cache", str(tmp_path / "cache"), "--quiet"])
    results = json.loads((out / "results.json").read_text())
    assert rc == 0 and results["config"]["centre"] == [-0.003, -0.003]
    assert "about (-3.00, -3.00) mm" in (out / "report.md").read_text()
    assert main(["eval", "--controller", str(tmp_path / "missing"), "--out", str(out), "--quiet"]) == 2


def test_keep_squeeze_is_passed_to_learned_skills(tmp_path: Path) -> None:
    from handsdk.skills.postures import load_postures

    stem = save_tiny(tmp_path / "net")
    (plain,) = resolve_controllers([str(stem)])
    (squeezing,) = resolve_controllers([str(stem)], SkillOptions(keep_squeeze=True))
    assert squeezing.label == "net +squeeze"
    postures = load_postures("sphere_40")
    assert squeezing.make_skill(postures).keep_squeeze and not plain.make_skill(postures).keep_squeeze
    (abrupt,) = resolve_controllers([str(stem)], SkillOptions(soft_start=0.0))
    assert abrupt.label == "net soft start 0 s" and abrupt.make_skill(postures).soft_start == 0.0
    # the grip reflex: on by default (the label names only what departs from the defaults)
    first, second = plain.make_skill(postures), plain.make_skill(postures)
    assert first.grip_reflex is not None and first.grip_reflex.floor == GRIP_FLOOR
    assert first.grip_reflex is not second.grip_reflex  # each skill its own (it keeps state over a motion)
    (firmer,) = resolve_controllers([str(stem)], SkillOptions(grip_floor=0.2))
    assert firmer.label == "net grip reflex 0.2 N" and firmer.make_skill(postures).grip_reflex.floor == 0.2
    (unreflexed,) = resolve_controllers([str(stem)], SkillOptions(grip_floor=None))
    assert unreflexed.label == "net no grip reflex" and unreflexed.make_skill(postures).grip_reflex is None
    # a network that does not read the taxels is not lent a tactile reflex
    blind_net = build("seed001-IV", hidden=(4, 4))  # an MLP on F/T and joints
    save_controller(tmp_path / "blind", blind_net, ModelCard.for_model("seed001-IV", blind_net))
    (blind,) = resolve_controllers([str(tmp_path / "blind")], SkillOptions(grip_floor=0.2))
    assert blind.label == "blind" and blind.make_skill(postures).grip_reflex is None
    with pytest.raises(ConfigurationError, match="floor"):
        SkillOptions(grip_floor=-0.1)
    out = tmp_path / "eval"
    assert main(["eval", "--controller", str(stem), "--keep-squeeze", "both", "--tasks", "push", "--trials", "1",
                 "--out", str(out), "--postures-cache", str(tmp_path), "--quiet"]) == 0
    labels = [r["controller"] for r in json.loads((out / "results.json").read_text())["success"]]
    assert labels == ["interpolation", "net", "net +squeeze"]


def test_offsets_without_a_start_grasp_are_reported_not_counted(tmp_path: Path) -> None:
    from handsdk.config import seed_rig_config
    from handsdk.evaluation.protocols import Results, interpolation_controller
    from handsdk.evaluation.report import NO_GRASP
    from handsdk.rig import Rig
    from handsdk.sim.tasks import run_episode
    from handsdk.skills.interpolation import InterpolationSkill
    from handsdk.skills.postures import load_postures

    postures = load_postures("sphere_40")
    corner = (-0.0075, -0.0075, 0.0)  # beyond the start grasp's reach: the object falls
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        skill = InterpolationSkill(postures)
        none = run_episode(rig, skill, postures, TWIST, corner)
        held = run_episode(rig, skill, postures, TWIST, (0.0, 0.0, 0.0))
    assert not none.grasped and none.reason == "no grasp" and none.steps == 0 and not none.success
    assert held.grasped and held.success
    config = EvalConfig(tasks=(TWIST,), trials=2, grid_half_width=0.0075, grid_repeats=1)
    tagged = [dataclasses.replace(o, controller="interpolation", extra={"protocol": p, "object": "sphere_40"})
              for p in ("success", "grid") for o in (none, held)]
    results = Results(config, [interpolation_controller()], tagged)
    row = success_summary(results)[0]
    assert (row["trials"], row["successes"], row["no_grasp"]) == (1, 1, 1)
    cells = grid_summary(results)[0]
    assert cells["successes"][0][0] == NO_GRASP and cells["successes"][3][3] == 1
    assert cells["positions"] == 48 and cells["no_grasp"] == 1
    write_report(results, tmp_path)
    assert "no controller runs" in (tmp_path / "report.md").read_text()


def _outcome(controller: str, protocol: str, offset: tuple[float, float], success: bool, seed: int,
             grasped: bool = True) -> Outcome:
    return Outcome(task=TWIST, offset=(offset[0], offset[1], 0.0), success=success, dropped=not success,
                   posture_reached=True, contacts_reached=success, posture_error=0.0, contact_errors=(0.0, 0.0),
                   final_contacts=(None, None), steps=1, controller=controller, grasped=grasped,
                   extra={"protocol": protocol, "object": "sphere_40", "seed": seed, "task": TWIST})


def test_hard_offsets_are_where_interpolation_succeeds_in_fewer_than_half(tmp_path: Path) -> None:
    from handsdk.evaluation.protocols import EvalController, Results, interpolation_controller
    from handsdk.evaluation.report import hard_summary

    net = EvalController("net", lambda postures: None)  # type: ignore[arg-type,return-value]
    config = EvalConfig(tasks=(TWIST,), trials=4, half_width=0.005, grid_half_width=0.0075, grid_repeats=3)
    base_wins = {0: True, 1: False, 2: False, 3: False}
    net_wins = {0: False, 1: True, 2: False, 3: True}
    outcomes = [_outcome(c, "success", (0.001 * s, 0.0), wins[s], s, grasped=s != 3)
                for c, wins in (("interpolation", base_wins), ("net", net_wins)) for s in range(4)]
    # grid: (0, 0) interpolation 1/3 (hard), (2.5 mm, 0) 2/3 (not), (7.5 mm, 0) 0/3 (outside +-5 mm)
    for position, base, mine in (((0.0, 0.0), 1, 3), ((0.0025, 0.0), 2, 0), ((0.0075, 0.0), 0, 0)):
        outcomes += [_outcome("interpolation", "grid", position, r < base, r) for r in range(3)]
        outcomes += [_outcome("net", "grid", position, r < mine, r) for r in range(3)]
    results = Results(config, [interpolation_controller(), net], outcomes)
    rows = {r["protocol"]: r for r in hard_summary(results)}
    assert rows["success"]["offsets"] == 2  # seeds 1 and 2; seed 3 never grasped
    assert (rows["success"]["baseline_successes"], rows["success"]["successes"], rows["success"]["trials"]) == (0, 1, 2)
    assert rows["grid"]["offsets"] == 1 and rows["grid"]["baseline_trials"] == 3
    assert (rows["grid"]["baseline_successes"], rows["grid"]["successes"]) == (1, 3)
    assert hard_summary(Results(config, [net], [o for o in outcomes if o.controller == "net"])) == []
    write_report(results, tmp_path)
    assert "fewer than half" in (tmp_path / "report.md").read_text()
    saved = json.loads((tmp_path / "results.json").read_text())["where_interpolation_fails"]
    assert [r["successes"] for r in saved] == [1, 3]
    assert saved[1]["interval_95"][1] == 1.0 and 0.43 < saved[1]["interval_95"][0] < 0.44  # 3 of 3
    assert "3/3 (43-100%)" in (tmp_path / "report.md").read_text()
    # a square of +-1 mm about (2.5 mm, 0) holds seeds 2 and 3 and the (2.5 mm, 0) grid position
    # (not hard), not (0, 0)
    aimed = Results(config.model_copy(update={"centre": (0.0025, 0.0), "half_width": 0.001}),
                    [interpolation_controller(), net], outcomes)
    assert [(r["protocol"], r["offsets"]) for r in hard_summary(aimed)] == [("success", 1), ("grid", 0)]
    write_report(aimed, tmp_path / "aimed")  # no grid position is hard there: nothing to judge, no interval
    grid_row = next(line for line in (tmp_path / "aimed" / "report.md").read_text().splitlines()
                    if line.startswith("| net | twist | sphere_40 | grid"))
    assert grid_row.endswith("| 0 | 0/0 | - |")


def test_the_report_says_how_the_fingers_closed() -> None:
    from handsdk.evaluation.report import render_markdown

    for force, text in ((None, "close to the start as solved"), (0.2, "pressing each pad on to 0.2 N")):
        assert text in render_markdown(protocols.Results(EvalConfig(), [], grasp_force=force), [], [], [])
