"""Interpolation control's episodes reused from an earlier evaluation (handsdk eval --baseline-from)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from handsdk.cli import main
from handsdk.evaluation import protocols
from handsdk.evaluation.baseline import load_baseline
from handsdk.evaluation.protocols import EvalConfig, EvalController, evaluate
from handsdk.evaluation.report import hard_summary, outcome_record, write_report
from handsdk.interfaces.errors import ConfigurationError
from handsdk.sim.tasks import Outcome
from handsdk.skills.base import PUSH
from handsdk.skills.interpolation import InterpolationSkill

CONFIG = EvalConfig(tasks=(PUSH,), objects=("sphere_40",), trials=3, seed=2)


def other() -> EvalController:
    """A second controller that is cheap to run: interpolation under another name."""
    return EvalController("other", lambda postures: InterpolationSkill(postures))


@pytest.fixture(scope="module")
def earlier(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An evaluation with interpolation control beside the other controller, written as handsdk eval does."""
    out = tmp_path_factory.mktemp("earlier")
    write_report(evaluate([protocols.interpolation_controller(), other()], CONFIG, quiet=True), out)
    return out


def test_a_reused_baseline_runs_only_the_other_controllers_and_scores_the_same(earlier: Path) -> None:
    ran: list[Outcome] = []
    again = evaluate([other()], CONFIG, baseline=load_baseline(earlier), quiet=True, on_outcome=ran.append)
    assert [o.controller for o in ran] == ["other"] * 3  # no interpolation episode ran
    assert [c.label for c in again.controllers] == ["interpolation", "other"]
    saved = json.loads((earlier / "results.json").read_text())
    assert hard_summary(again) == saved["where_interpolation_fails"]
    assert [o.extra["postures"] for o in again.outcomes] == [again.outcomes[0].extra["postures"]] * 6


def test_a_baseline_of_other_trials_or_postures_is_refused_before_any_episode(earlier: Path) -> None:
    baseline = load_baseline(earlier)
    ran: list[Outcome] = []
    with pytest.raises(ConfigurationError, match="lacks 3 of interpolation's 3 trials"):
        evaluate([other()], CONFIG.model_copy(update={"seed": 3}), baseline=baseline, on_outcome=ran.append)
    with pytest.raises(ConfigurationError, match="lacks 2 of interpolation's 5"):  # two trials more
        evaluate([other()], CONFIG.model_copy(update={"trials": 5}), baseline=baseline, on_outcome=ran.append)
    elsewhere = [dataclasses.replace(o, extra={**o.extra, "postures": "0" * 16}) for o in baseline]
    with pytest.raises(ConfigurationError, match="on other postures"):
        evaluate([other()], CONFIG, baseline=elsewhere, on_outcome=ran.append)
    with pytest.raises(ConfigurationError, match="with another --encoder-error .* at 0.0 rad against 0.02"):
        evaluate([other()], CONFIG.model_copy(update={"encoder_error": 0.02}), baseline=baseline,
                 on_outcome=ran.append)
    with pytest.raises(ConfigurationError, match="both a controller and the reused baseline"):
        evaluate([protocols.interpolation_controller()], CONFIG, baseline=baseline, on_outcome=ran.append)
    assert ran == []


def test_load_baseline_errors(tmp_path: Path, earlier: Path) -> None:
    with pytest.raises(ConfigurationError, match="no outcomes.jsonl"):
        load_baseline(tmp_path)
    lines = (earlier / "outcomes.jsonl").read_text().splitlines()
    (tmp_path / "outcomes.jsonl").write_text("\n".join(lines[:1] + ["{garbage"]) + "\n")
    with pytest.raises(ConfigurationError, match=r"outcomes.jsonl:2: not an episode's outcome"):
        load_baseline(tmp_path)
    (tmp_path / "outcomes.jsonl").write_text(json.dumps({"controller": "interpolation", "task": 1.0}) + "\n")
    with pytest.raises(ConfigurationError, match=":1: not an episode's outcome"):
        load_baseline(tmp_path)
    others = [line for line in lines if json.loads(line)["controller"] != "interpolation"]
    (tmp_path / "outcomes.jsonl").write_text("\n".join(others) + "\n")
    with pytest.raises(ConfigurationError, match="no interpolation episodes"):
        load_baseline(tmp_path / "outcomes.jsonl")


def test_cli_reuses_a_baseline_and_refuses_contradictions(earlier: Path, tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    common = ["eval", "--tasks", "push", "--trials", "3", "--seed", "2", "--quiet"]
    assert main([*common, "--controller", "interpolation", "--baseline-from", str(earlier)]) == 2
    assert main([*common, "--no-baseline", "--baseline-from", str(earlier)]) == 2
    assert "leave out --no-baseline" in capsys.readouterr().err
    assert main([*common, "--seed", "5", "--baseline-from", str(earlier), "--out", str(tmp_path / "x")]) == 2
    assert "the same --objects" in capsys.readouterr().err


finite = st.floats(-1.0, 1.0, allow_nan=False)
contacts = st.one_of(st.none(), st.tuples(finite, finite))


@given(offset=st.tuples(finite, finite, finite), errors=st.tuples(st.one_of(finite, st.just(math.inf)), finite),
       final=st.tuples(contacts, contacts), success=st.booleans(), grasped=st.booleans())
def test_outcome_records_read_back_as_they_were_written(offset: tuple[float, float, float],
                                                        errors: tuple[float, float],
                                                        final: tuple[tuple[float, float] | None, ...],
                                                        success: bool, grasped: bool) -> None:
    o = Outcome(task=1.0, offset=offset, success=success, dropped=not success, posture_reached=True,
                contacts_reached=success, posture_error=0.1, contact_errors=errors, final_contacts=final,  # type: ignore[arg-type]
                steps=450, controller="interpolation", reason="x", extra={"seed": 3, "task": "push"},
                grasped=grasped)
    assert Outcome.from_record(json.loads(json.dumps(outcome_record(o)))) == o


def test_a_grid_baseline_is_reused_at_every_position(tmp_path: Path) -> None:
    # the grid runs the same trial seeds at every position: each position's own episode is reused
    grid = EvalConfig(tasks=(PUSH,), objects=("sphere_40",), trials=0, grid_half_width=0.0025, grid_repeats=1)
    write_report(evaluate([protocols.interpolation_controller(), other()], grid, quiet=True), tmp_path)
    baseline = load_baseline(tmp_path)
    assert len({o.extra["seed"] for o in baseline}) == 1 and len(baseline) == 9
    ran: list[Outcome] = []
    again = evaluate([other()], grid, baseline=baseline, quiet=True, on_outcome=ran.append)
    assert [o.controller for o in ran] == ["other"] * 9
    reused = again.select("grid", controller="interpolation", task=PUSH)
    assert sorted(o.offset for o in reused) == sorted(o.offset for o in baseline)
