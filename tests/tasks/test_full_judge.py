"""The full judge (issue 39): the grasp's measures, each criterion's verdict, re-judging stored
outcomes, and both judges side by side in the evaluation's table."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.config import seed_rig_config
from handsdk.evaluation.judges import judge_rows, main, read_outcomes
from handsdk.evaluation.report import outcome_record
from handsdk.interfaces import ConfigurationError
from handsdk.rig import Rig
from handsdk.sim.tasks import GraspMeasures, Outcome, PinchTask, failure_of, rejudge, run_episode, verdict
from handsdk.sim.tasks.grasp_judge import (
    DROP_HEIGHT,
    GRASP,
    JOINT_MARGIN,
    OPPOSITION_TOLERANCE,
    PINCH_AXIS_TOLERANCE,
    Arrangement,
    Tolerances,
    measures_of,
)
from handsdk.skills import InterpolationSkill
from handsdk.skills.postures import load_postures

POSTURES = load_postures("sphere_40")
REFERENCE = Arrangement((0.0, 1.0, 0.0), 160.0)


def tilted(degrees: float) -> tuple[float, float, float]:
    """The reference's pinch axis turned by ``degrees`` about the palm's z."""
    a = math.radians(degrees)
    return (-math.sin(a), math.cos(a), 0.0)


def measures(**change: object) -> GraspMeasures:
    """A grasp that meets every criterion, with ``change`` applied."""
    good = GraspMeasures(object_height=0.15, contact_errors=(0.001, 0.001), joint_margins=(0.3,) * 8,
                         arrangement=REFERENCE, reference=REFERENCE, posture_error=0.1)
    return dataclasses.replace(good, **change)  # type: ignore[arg-type]


@pytest.mark.parametrize(("change", "failure"), [
    ({"object_height": DROP_HEIGHT - 0.01}, "dropped"),
    ({"contact_errors": (0.001, math.inf)}, "dropped"),
    ({"contact_errors": (0.004, 0.001)}, "contacts"),
    ({"arrangement": Arrangement(tilted(PINCH_AXIS_TOLERANCE + 1), 160.0)}, "arrangement"),
    ({"arrangement": Arrangement((0.0, 1.0, 0.0), 160.0 - OPPOSITION_TOLERANCE - 1)}, "arrangement"),
    ({"joint_margins": (0.3,) * 7 + (JOINT_MARGIN / 2,)}, "joint limit"),
    ({"reference": None}, "arrangement"),
])
def test_each_criterion_fails_the_full_judge_on_its_own(change: dict[str, object], failure: str) -> None:
    m = measures(**change)
    assert verdict(m, "full").failure == failure
    # the contacts judge reads only the drop and the contacts
    assert verdict(m, "contacts").success == (failure not in ("dropped", "contacts"))


def test_within_every_tolerance_the_grasp_succeeds_and_more_opposition_is_no_fault() -> None:
    assert verdict(measures(arrangement=Arrangement(tilted(PINCH_AXIS_TOLERANCE - 1), 179.0)), "full").success
    m = measures(arrangement=Arrangement(tilted(10.0), 150.0))
    assert m.pinch_axis_error == pytest.approx(10.0) and m.opposition_loss == pytest.approx(10.0)
    assert verdict(measures(joint_margins=(0.3,) * 7 + (0.0,)), "full").reason.startswith("thumb_3 ")
    with pytest.raises(ConfigurationError, match="unknown judge"):
        verdict(measures(), "eyeball")  # type: ignore[arg-type]


finite = st.floats(-10, 10, allow_nan=False)
arrangements = st.none() | st.builds(lambda x, y, z, o: Arrangement((x, y, z), o), finite, finite, finite,
                                     st.floats(0, 180))


@given(height=finite, errors=st.tuples(st.floats(0, 1) | st.just(math.inf), st.floats(0, 1) | st.just(math.inf)),
       margins=st.lists(finite, min_size=8, max_size=8), now=arrangements, ref=arrangements, posture=finite)
def test_measures_survive_json_and_judge_the_same_after(height: float, errors: tuple[float, float],
                                                        margins: list[float], now: Arrangement | None,
                                                        ref: Arrangement | None, posture: float) -> None:
    m = GraspMeasures(height, errors, tuple(margins), now, ref, posture)
    back = GraspMeasures.from_dict(json.loads(json.dumps(m.to_dict(), allow_nan=False)))
    assert back == m
    assert verdict(back, "full") == verdict(m, "full") and verdict(back, "contacts") == verdict(m, "contacts")


def test_stored_measures_that_lack_a_field_are_a_clear_error() -> None:
    record = measures().to_dict()
    del record["joint_margins"]
    with pytest.raises(ConfigurationError, match="joint_margins"):
        GraspMeasures.from_dict(record)


@pytest.fixture(scope="module")
def centred_and_off() -> tuple[Outcome, Outcome]:
    """Interpolation's push from the centre, and from (-5, -5) mm where the start grasp is less
    opposed (its contacts end 4 mm off and its pads turned 16-17 degrees further apart)."""
    postures = POSTURES.pressing_to(0.05)
    got = []
    for offset in ((0.0, 0.0, 0.0), (-0.005, -0.005, 0.0)):
        with Rig.from_config(seed_rig_config(seed=0)) as rig:
            got.append(run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, "push", offset))
    return got[0], got[1]


def test_the_centred_trial_is_its_own_reference(centred_and_off: tuple[Outcome, Outcome]) -> None:
    centred, _ = centred_and_off
    m = measures_of(centred)
    assert m is not None and m.arrangement is not None and m.reference is not None
    assert m.pinch_axis_error == pytest.approx(0.0, abs=0.5) and m.opposition_loss == pytest.approx(0.0, abs=0.5)
    assert centred.success and centred.reason == "success"
    assert min(m.joint_margins) > JOINT_MARGIN  # interpolation keeps off its limits
    # a tighter criterion, applied again to the stored values, fails it on that criterion alone
    assert rejudge(centred, "full", Tolerances(joint_margin=min(m.joint_margins) + 0.01)).reason.endswith(
        "from its limit")
    assert not verdict(m, "full", Tolerances(pinch_axis=-1.0)).success


def test_the_off_centre_push_is_measured_turned_away(centred_and_off: tuple[Outcome, Outcome]) -> None:
    _, off = centred_and_off
    m = measures_of(off)
    assert m is not None and m.opposition_loss is not None
    assert m.opposition_loss > OPPOSITION_TOLERANCE  # the pads face each other less than the reference's
    assert failure_of(off, "contacts") == "contacts" and failure_of(off, "full") == "contacts"
    # with the contact tolerance widened, the arrangement is what the full judge fails it on
    assert verdict(m, "full", Tolerances(contact=0.01)).failure == "arrangement"
    assert verdict(m, "contacts", Tolerances(contact=0.01)).success


def test_a_task_judged_by_the_contacts_keeps_the_measures_for_the_full_judge() -> None:
    postures = POSTURES.pressing_to(0.05)
    task = PinchTask(postures, "push", judge="contacts")
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        outcome = run_episode(rig, InterpolationSkill(postures, period=rig.period), postures, task)
    assert outcome.success and GRASP in outcome.extra
    assert rejudge(outcome, "full").success == verdict(measures_of(outcome), "full").success  # type: ignore[arg-type]


def test_outcomes_recorded_before_the_measures_judge_only_by_the_contacts(
        centred_and_off: tuple[Outcome, Outcome]) -> None:
    old = dataclasses.replace(centred_and_off[0], extra={})
    assert rejudge(old, "contacts") == old
    with pytest.raises(ConfigurationError, match="no grasp measures"):
        rejudge(old, "full")


def test_stored_outcomes_are_judged_again_side_by_side(centred_and_off: tuple[Outcome, Outcome],
                                                        tmp_path: object, capsys: pytest.CaptureFixture[str]) -> None:
    from pathlib import Path

    path = Path(str(tmp_path)) / "outcomes.jsonl"
    path.write_text("".join(json.dumps(outcome_record(o)) + "\n" for o in centred_and_off))
    stored = read_outcomes(path)
    assert [o.success for o in stored] == [o.success for o in centred_and_off]
    (row,) = judge_rows(stored)
    assert (row["trials"], row["contacts"], row["full"]) == (2, 1, 1)
    assert row["failures"] == {"dropped": 0, "contacts": 1, "arrangement": 0, "joint limit": 0}
    assert main([str(path)]) == 0 and "| interpolation | push |" in capsys.readouterr().out
    (strict,) = judge_rows(stored, Tolerances(pinch_axis=-1.0))  # no axis is within a negative angle
    assert (strict["contacts"], strict["full"], strict["failures"]["arrangement"]) == (1, 0, 1)
    assert main([str(path), "--angle-tolerance-deg", "-1"]) == 0
    assert "| interpolation | push | - | 2 | 1 | 0 | 0 | 1 | 1 | 0 |" in capsys.readouterr().out  # no protocol: run_episode
    path.write_text("not json\n")
    assert main([str(path)]) == 2


def test_the_reference_arrangement_follows_the_world() -> None:
    from handsdk.sim.config import SimConfig
    from handsdk.sim.tasks.reference import reference_arrangement

    postures = POSTURES.pressing_to(0.05)
    made: list[PinchTask] = []

    def contacts_task() -> PinchTask:
        made.append(PinchTask(postures, 1.0, judge="contacts", measure_reference=False))
        return made[-1]

    a = reference_arrangement(postures, 1.0, SimConfig(), contacts_task)
    assert a is not None and reference_arrangement(postures, 1.0, SimConfig(seed=7), contacts_task) == a  # seeds set aside
    assert reference_arrangement(postures, 1.0, SimConfig(hand_drive="torque"), contacts_task) == a  # the CAN emulator's world
    assert len(made) <= 1  # measured once, then kept
    assert np.isclose(np.linalg.norm(a.pinch_axis), 1.0) and 90.0 < a.opposition <= 180.0


def test_the_demo_shows_the_full_verdict_and_where_the_contacts_alone_pass(
        centred_and_off: tuple[Outcome, Outcome]) -> None:
    from handsdk.demo import cell

    centred, off = centred_and_off
    assert cell(centred) == "success" and cell(off) == off.reason == "contacts off by 4.0 mm"
    turned = dataclasses.replace(centred, success=False, reason="pinch axis off by 20.0 deg")
    assert cell(turned) == "pinch axis off by 20.0 deg (contacts ok)"


def test_a_grid_is_drawn_by_the_full_judges_verdicts(centred_and_off: tuple[Outcome, Outcome]) -> None:
    from handsdk.evaluation.judges import failure_maps

    centred, off = centred_and_off
    grid = [dataclasses.replace(o, extra={**o.extra, "protocol": "grid", "task": 1.0}) for o in (centred, off)]
    drawn = failure_maps(grid).splitlines()
    # rows from +y down, columns from -x: the centre at the top right, (-5, -5) mm at the bottom left
    assert drawn[0].startswith("interpolation, push") and drawn[1:] == ["  S", "C  "]


@pytest.mark.parametrize("judge", ["contacts", "full"])
def test_an_evaluation_reports_the_judge_it_was_asked_for(judge: str) -> None:
    from handsdk.evaluation.protocols import EvalConfig, evaluate, interpolation_controller

    config = EvalConfig(tasks=(1.0,), trials=2, seed=4, judge=judge)  # type: ignore[arg-type]
    seen: list[Outcome] = []
    results = evaluate([interpolation_controller()], config, quiet=True, on_outcome=seen.append)
    assert len(results.outcomes) == 2 and seen == results.outcomes  # the live callback sees the same verdicts
    for o in results.outcomes:
        assert o.success == verdict(measures_of(o), judge).success  # type: ignore[arg-type]
