"""A library function under every research command: ``train``, ``evaluate``, ``collect`` and
``rollouts`` run from Python on the pydantic configurations the commands fill."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from handsdk.demonstrations.run import CollectRun, RolloutsRun, collect, rollouts
from handsdk.evaluation.protocols import EvalConfig
from handsdk.evaluation.run import EvaluationRun, evaluate
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.policy import ControllerPolicy
from handsdk.training.run import TrainRun, train


def test_train_from_python(tmp_path: Path) -> None:
    trained = train(TrainRun(synthetic=True, arch="seed001-IV", training={"epochs": 1}, out=tmp_path, quiet=True))
    assert trained.weights == tmp_path / "seed001-IV.safetensors" and trained.metrics.epochs_run == 1
    assert ControllerPolicy.from_file(tmp_path / "seed001-IV").card.data.source == "synthetic"
    with pytest.raises(ConfigurationError, match="give --data"):
        train(TrainRun(out=tmp_path))
    with pytest.raises(ConfigurationError, match="epochs: Input should be greater than or equal to 1"):
        train(TrainRun(synthetic=True, arch="seed001-IV", training={"epochs": 0}, out=tmp_path))


def test_collect_then_rollouts_from_python(tmp_path: Path) -> None:
    [report] = collect(CollectRun(out=tmp_path / "demos", tasks=("push",), trials=1, demonstrator="interpolation",
                                  quiet=True))
    assert report.kept == 1 and len(list((tmp_path / "demos" / "push").glob("*.h5"))) >= 1
    assert json.loads((tmp_path / "demos" / "collection.json").read_text())[0]["kept"] == 1
    [rolled] = rollouts(RolloutsRun(out=tmp_path / "dagger", controller="pretrained:twist_push", tasks=("push",),
                                    trials=1, quiet=True))
    assert rolled.kept == 1 and json.loads((tmp_path / "dagger" / "rollouts.json").read_text())[0]["learner"] == \
        "pretrained:twist_push"
    with pytest.raises(ConfigurationError, match="goes with the learned demonstrator"):
        collect(CollectRun(out=tmp_path / "x", controller="pretrained:twist_push"))
    with pytest.raises(ConfigurationError, match="not one network"):
        rollouts(RolloutsRun(out=tmp_path / "x", controller="interpolation"))
    assert not (tmp_path / "x").exists()


def test_evaluate_from_python(tmp_path: Path) -> None:
    run = EvaluationRun(controllers=("interpolation",), protocol=EvalConfig(tasks=("push",), trials=1),
                        postures_cache=None, out=tmp_path, quiet=True)
    evaluation = evaluate(run)
    [outcome] = evaluation.results.select("success", controller="interpolation")
    assert outcome.task == 1.0 and (tmp_path / "report.md") in evaluation.written
    with pytest.raises(ConfigurationError, match="leave out --no-baseline"):
        evaluate(run.model_copy(update={"baseline": False, "baseline_from": tmp_path}))
    with pytest.raises(ConfigurationError, match="unknown controller 'nonsense'"):
        evaluate(run.model_copy(update={"controllers": ("nonsense",)}))
