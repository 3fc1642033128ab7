"""Recorded episodes -> datasets, and the ``handsdk train`` command end to end."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
import torch

from handsdk.cli import main
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.policy import ControllerPolicy
from handsdk.training.episodes import (
    episode_datasets,
    episode_objects,
    find_episodes,
    repeat_episodes,
    split_episodes,
)

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))  # the data tests' fake recorded rig
from data_rigs import record_fake_episodes

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("runs")
    record_fake_episodes(root, n_episodes=5, n_steps=30)  # tasks alternate twist, push
    return root


def test_split_by_trial_and_datasets(runs: Path) -> None:
    paths = find_episodes([runs])
    train, val = split_episodes(paths, 0.4, seed=0)
    assert not set(train) & set(val) and len(train) + len(val) == 5
    seq_train, seq_val = episode_datasets(train, val, recurrent=True)
    assert seq_val is not None and seq_val.normalizer is seq_train.normalizer  # type: ignore[attr-defined]
    assert seq_train[0]["joints"].dim() == 2
    steps, _ = episode_datasets(train, [], recurrent=False)
    assert steps[0]["joints"].shape == (8,)
    assert episode_objects(paths)[0].startswith("sphere 40 mm")
    assert len(find_episodes([runs], tasks=["push"])) == 2
    with pytest.raises(ConfigurationError):
        find_episodes([runs], tasks=["wave"])


def test_repeat_weighs_one_folders_episodes_more(runs: Path, tmp_path: Path) -> None:
    paths = find_episodes([runs])
    assert repeat_episodes(paths, {runs: 3}) == [p for p in paths for _ in range(3)]
    assert repeat_episodes(paths, {tmp_path: 4}) == paths  # no episode under it
    with pytest.raises(ConfigurationError, match="at least 1"):
        repeat_episodes(paths, {runs: 0})


def test_train_command_repeats_training_episodes_only(runs: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    args = ["train", "--data", str(runs), "--epochs", "1", "--window", "10", "--out", str(tmp_path), "--quiet",
            "--model-arg", "lstm_size=4", "--model-arg", "hidden=[4, 4]", "--val-fraction", "0.4"]
    assert main(args + ["--repeat", f"{runs}=2"]) == 0
    data = json.loads((tmp_path / "seed002-III.json").read_text())["data"]
    assert data["source"] == f"{runs} (repeat {runs} x2)"
    assert (data["n_train"], data["n_val"]) == (6, 2)  # 3 training trials twice, 2 once
    assert sum(int(label.split(" x")[1]) for label in data["tasks"]) == 3  # the card counts each once
    assert main(args + ["--repeat", f"{tmp_path}=2"]) == 2
    assert "not among --data" in capsys.readouterr().err
    for bad in (str(runs), f"{runs}=0"):  # refused while parsing
        with pytest.raises(SystemExit) as exit_:
            main(args + ["--repeat", bad])
        assert exit_.value.code == 2 and "FOLDER=K with K >= 1" in capsys.readouterr().err


def test_train_command_cuts_windows_from_the_first_step(runs: Path, tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    args = ["train", "--data", str(runs), "--epochs", "1", "--window", "10", "--out", str(tmp_path), "--quiet",
            "--model-arg", "lstm_size=4", "--model-arg", "hidden=[4, 4]"]
    assert main(args + ["--start-windows", "0.5"]) == 0
    assert json.loads((tmp_path / "seed002-III.json").read_text())["training"]["start_windows"] == 0.5
    assert main(args + ["--start-windows", "2"]) == 2
    assert "start_windows: Input should be less than or equal to 1" in capsys.readouterr().err


def test_train_command_writes_a_loadable_controller(runs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["train", "--data", str(runs), "--epochs", "2", "--window", "10", "--out", str(tmp_path),
                 "--model-arg", "lstm_size=16", "--model-arg", "hidden=[16, 16]", "--quiet", "--dtype", "float16",
                 "--part-weight", "joints=4"])
    assert code == 0
    assert "wrote" in capsys.readouterr().out
    card = json.loads((tmp_path / "seed002-III.json").read_text())
    assert card["data"]["objects"] and card["data"]["source"] == str(runs)
    assert card["kwargs"]["lstm_size"] == 16 and card["weights_dtype"] == "float16"
    assert card["training"]["part_weights"] == {"joints": 4.0}
    assert card["training"]["start_windows"] == 0.0
    assert (tmp_path / "checkpoints" / "seed002-III" / "best.safetensors").exists()
    policy = ControllerPolicy.from_file(tmp_path / "seed002-III")
    assert policy(torch.zeros(8).numpy(), torch.zeros(12).numpy(), torch.zeros(2, 24, 3).numpy()).shape == (8,)


def test_train_command_synthetic_and_list(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["train", "--list"]) == 0
    assert "seed002-IV" in capsys.readouterr().out
    assert main(["train", "--synthetic", "--arch", "seed001-IV", "--epochs", "1", "--out", str(tmp_path), "--quiet"]) == 0
    assert json.loads((tmp_path / "seed001-IV.json").read_text())["data"]["source"] == "synthetic"
    frozen = tmp_path / "frozen"
    assert main(["train", "--synthetic", "--arch", "seed001-IV", "--epochs", "1", "--freeze", "body.",
                 "--optimiser", "sgd", "--out", str(frozen), "--quiet"]) == 0
    training = json.loads((frozen / "seed001-IV.json").read_text())["training"]
    assert training["frozen"] == ["body."] and training["optimiser"] == "sgd"
    assert main(["train", "--out", str(tmp_path), "--quiet"]) == 2  # neither --data nor --synthetic
    assert "give --data" in capsys.readouterr().err
