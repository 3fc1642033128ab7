"""Designed postures: which objects the seeds' rolling motions can carry, and the command's errors."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from handsdk.cli import main
from handsdk.config import seed_rig_config
from handsdk.data.features import REACHED_START
from handsdk.evaluation.protocols import EvalConfig, evaluate, interpolation_controller
from handsdk.hands.allegro import CLOSING_JOINTS
from handsdk.interfaces.errors import ConfigurationError
from handsdk.interfaces.samples import HandState, Observation
from handsdk.rig import Rig
from handsdk.sim.tasks import run_episode, world_of
from handsdk.skills.base import PUSH, TWIST
from handsdk.skills.interpolation import InterpolationSkill
from handsdk.skills.postures import Postures, load_postures


def _observation() -> Observation:
    return Observation(0.0, HandState(0.0, "hand", load_postures("sphere_40").start, np.zeros(16)))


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


def test_an_object_the_twist_drops_keeps_its_push_alone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # a cube does not roll: the twist's centred reference trial drops it, the push holds it
    assert main(["postures", "--object", "cube_40", "--out", str(tmp_path / "cube_40.json")]) == 0
    assert "no goal at task -1: its centred reference trial dropped the object" in capsys.readouterr().err
    cube = load_postures(str(tmp_path / "cube_40.json"))
    assert set(cube.goals) == {PUSH} == set(cube.final_contacts) and "no goal at task -1" in cube.source
    cube.check_task("push")
    for task in ("twist", TWIST, 0.0):  # would run the push's motion: refused
        with pytest.raises(ConfigurationError, match="goals at task parameters \\[1.0\\] only"):
            cube.check_task(task)
    with pytest.raises(ConfigurationError, match="goals at task parameters"):
        InterpolationSkill(cube).reset(_observation(), "twist")


def test_an_object_every_task_drops_is_a_clear_error(monkeypatch: pytest.MonkeyPatch,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    from handsdk.skills.postures import design

    real = design.run_episode
    monkeypatch.setattr(design, "run_episode", lambda *a, **kw: dataclasses.replace(real(*a, **kw), dropped=True))
    assert main(["postures", "--object", "sphere_40"]) == 2
    assert "the centred reference trial of every task (-1.0, 1.0) dropped the object" in capsys.readouterr().err


def test_an_evaluation_skips_the_task_an_object_has_no_goal_for() -> None:
    results = evaluate([interpolation_controller()], EvalConfig(tasks=("twist", "push"), objects=("cube_40",), trials=1))
    assert [s for s in results.skipped if s.startswith("cube_40 twist: postures 'cube_40' have goals at task"
                                                       " parameters [1.0] only, not -1.0")]
    assert [o.extra["task"] for o in results.outcomes] == [PUSH]


def _held_after_grasp(postures: Postures, offset: tuple[float, float, float]) -> bool:
    from handsdk.sim.tasks import place_and_grasp

    with Rig.from_config(seed_rig_config(object={"shape": "sphere", "size": 0.04})) as rig:
        place_and_grasp(rig, postures, offset)
        world = world_of(rig)
        return not world.is_dropped() and None not in (world.contact_location("index"),
                                                       world.contact_location("thumb"))


def test_a_firmer_start_grasp_holds_the_sphere_towards_the_index_pads_base(tmp_path: Path) -> None:
    # Stage x = -7.5 mm, the push grid's edge towards the base of the index pad: the solved
    # pinch lets the 40 mm sphere slip out as the stage lets go; 0.02 rad more flexion holds it.
    assert main(["postures", "--out", str(tmp_path / "solved.json")]) == 0
    assert main(["postures", "--start-flex", "0.02", "--out", str(tmp_path / "firm.json")]) == 0
    solved, firm = load_postures(str(tmp_path / "solved.json")), load_postures(str(tmp_path / "firm.json"))
    np.testing.assert_allclose((firm.start - solved.start)[list(CLOSING_JOINTS)], 0.02)
    np.testing.assert_allclose(firm.start - firm.pregrasp, solved.start - solved.pregrasp)
    for tau in solved.goals:  # the goals are the solved pinch's, whatever the start's squeeze
        np.testing.assert_allclose(firm.goals[tau], solved.goals[tau], atol=1e-6)
    assert "flexed 0.02 rad" in firm.source
    edge = (-0.0075, 0.0, 0.0)
    assert not _held_after_grasp(solved, edge)
    assert _held_after_grasp(firm, edge)


def test_a_guarded_close_presses_on_only_where_the_pads_are_light(tmp_path: Path) -> None:
    # item 19: at x = -7.5 mm the solved start touches neither pad and the sphere slips out; a
    # close that presses each pad to 0.05 N holds it, the skill starts from the grasp reached,
    # and at the centre the close presses on not at all
    assert main(["postures", "--grasp-force", "0.05", "--out", str(tmp_path / "guarded.json")]) == 0
    guarded = load_postures(str(tmp_path / "guarded.json"))
    assert main(["postures", "--grasp-force", "0", "--out", str(tmp_path / "none.json")]) == 2
    assert not (tmp_path / "none.json").exists()
    assert guarded.grasp_force == 0.05 and json.loads((tmp_path / "guarded.json").read_text())["grasp_force_n"] == 0.05
    solved = dataclasses.replace(guarded, grasp_force=None)
    edge = (-0.0075, 0.0, 0.0)
    assert not _held_after_grasp(solved, edge)
    for offset, flexed in ((edge, True), ((0.0, 0.0, 0.0), False)):
        with Rig.from_config(seed_rig_config(object={"shape": "sphere", "size": 0.04}, seed=0)) as rig:
            skill = InterpolationSkill(guarded)
            outcome = run_episode(rig, skill, guarded, "push", offset, max_steps=1)
        assert outcome.grasped
        added = skill.postures.start - guarded.start
        assert np.all(added[list(CLOSING_JOINTS)] > 0) == flexed and np.count_nonzero(added) == (2 if flexed else 0)
        np.testing.assert_array_equal(skill.postures.goals[1.0], guarded.goals[1.0])
        # the outcome records the start reached, so that training corrects the motion run from it
        np.testing.assert_array_equal(outcome.extra[REACHED_START], skill.postures.start)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        assert REACHED_START not in run_episode(rig, InterpolationSkill(solved), solved, "push", max_steps=1).extra


def test_the_shipped_sphere_postures_are_the_design() -> None:
    from handsdk.sim.config import ObjectConfig
    from handsdk.skills.postures.design import solve_postures

    solved = solve_postures(ObjectConfig(shape="sphere", size=0.04))
    shipped = load_postures("sphere_40")
    np.testing.assert_allclose(shipped.start, solved.start, atol=1e-9)
    np.testing.assert_allclose(shipped.pregrasp, solved.pregrasp, atol=1e-9)
    for tau in shipped.goals:
        np.testing.assert_allclose(shipped.goals[tau], solved.goals[tau], atol=1e-6)


def test_a_postures_file_replaces_the_postures_it_names(tmp_path: Path,
                                                        capsys: pytest.CaptureFixture[str]) -> None:
    from handsdk.skills.postures.cache import ObjectSpec, PostureCache

    firm = load_postures("sphere_40")
    firm = dataclasses.replace(firm, start=firm.start + 0.01)
    firm.save(tmp_path / "firm.json")
    sphere = ObjectSpec.parse("sphere_40")
    cache = PostureCache(files=[tmp_path / "firm.json"])
    assert cache.unused == ["sphere_40"]
    np.testing.assert_array_equal(cache.get(sphere).start, firm.start)
    assert cache.unused == []
    np.testing.assert_array_equal(PostureCache().get(sphere).start, load_postures("sphere_40").start)
    with pytest.raises(ConfigurationError, match="two postures files name 'sphere_40'"):
        PostureCache(files=[tmp_path / "firm.json", tmp_path / "firm.json"])
    assert main(["eval", "--trials", "1", "--postures", str(tmp_path / "none.json"), "--out", str(tmp_path)]) == 2
    assert "no postures named" in capsys.readouterr().err
