"""The simulated encoders' error (``--encoder-error``) reaches every trial and is recorded with it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handsdk.cli import main
from handsdk.evaluation import protocols
from handsdk.evaluation.protocols import EvalConfig, evaluate
from handsdk.evaluation.report import render_markdown, success_summary
from handsdk.sim.config import ObjectConfig, SimConfig
from handsdk.sim.tasks import ENCODER_ERROR, trial_rig_config
from handsdk.skills.base import PUSH


def test_the_rig_config_names_the_error_only_when_set() -> None:
    exact = trial_rig_config(3, ObjectConfig())
    assert "sensors" not in exact["sim"]  # rigs and files as they were without it
    assert exact["sim"]["seed"] == 3
    erring = trial_rig_config(3, ObjectConfig(size=0.05), 0.02)
    assert SimConfig.model_validate(erring["sim"]).sensors.encoder_error == 0.02
    assert erring["sim"]["object"]["size"] == 0.05


def test_an_evaluation_runs_its_trials_with_the_error_and_records_it() -> None:
    config = EvalConfig(tasks=(PUSH,), objects=("sphere_40",), trials=2, seed=4)
    exact = evaluate([protocols.interpolation_controller()], config, quiet=True)
    erring = evaluate([protocols.interpolation_controller()], config.model_copy(update={"encoder_error": 0.03}),
                      quiet=True)
    assert all(ENCODER_ERROR not in o.extra for o in exact.outcomes)
    assert all(o.extra[ENCODER_ERROR] == 0.03 for o in erring.outcomes)
    # the same offsets, but the fingers did not end where they did with exact encoders
    ends = [np.array([o.contact_errors for o in r.outcomes], dtype=float) for r in (exact, erring)]
    assert [o.offset for o in exact.outcomes] == [o.offset for o in erring.outcomes]
    assert not np.allclose(ends[0], ends[1], atol=1e-4, equal_nan=True)
    assert "miss their encoders by up to 0.03 rad" in render(erring)
    assert "miss their encoders" not in render(exact)


def render(results: protocols.Results) -> str:
    return render_markdown(results, success_summary(results), [], [])


@pytest.mark.parametrize("value", ["nan", "-0.01", "0.2", "lots"])
def test_the_clis_refuse_an_impossible_error(value: str, capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    for command in (["eval", "--trials", "1"], ["collect", "--out", str(tmp_path)],
                    ["ceiling", "--data", str(tmp_path)], ["rollouts", "--learner", "x", "--out", str(tmp_path)]):
        with pytest.raises(SystemExit) as exit_:
            main([*command, "--encoder-error", value])
        assert exit_.value.code == 2
        assert "--encoder-error" in capsys.readouterr().err
