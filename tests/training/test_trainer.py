"""The training loop on tiny synthetic data."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.card import load_controller
from handsdk.models.registry import build
from handsdk.training.config import TrainConfig
from handsdk.training.synthetic import SyntheticSteps, SyntheticTrials
from handsdk.training.trainer import fit, resolve_device, seed_everything

torch.set_num_threads(1)
SMALL = {"tactile_fc": (32, 20), "hidden": (32, 32), "lstm_size": 32}
FAST = TrainConfig(epochs=6, batch_size=8, window=20, windows_per_item=2, patience=None, device="cpu",
                   checkpoint_every=2)


def train_small(name: str = "seed002-III", config: TrainConfig = FAST, seed: int = 0, **kw: object):  # type: ignore[no-untyped-def]
    seed_everything(seed)
    net = build(name, **{**SMALL, **kw})
    return fit(net, SyntheticTrials(8, 30, seed=0), SyntheticTrials(4, 30, seed=1), config,
               architecture=name, quiet=True)


def test_loss_falls_and_the_card_says_so() -> None:
    result = train_small()
    history = result.card.metrics.history
    assert len(history) == 6 and history[-1]["val_loss"] < history[0]["val_loss"]
    m = result.card.metrics
    assert m.best_epoch is not None and m.val_loss == min(h["val_loss"] for h in history)
    assert m.device == "cpu" and m.optimiser_steps == 6 * 2  # 16 windows / 8 per batch
    assert result.card.data.n_train == 8 and result.card.data.tasks == ["push", "twist"]
    assert result.card.training["window"] == 20
    assert result.card.normalisation.bounds("tactile") is not None  # taken from the dataset
    assert not result.model.training


def test_same_seed_same_weights_other_seed_other_weights() -> None:
    a, b, c = train_small(seed=3), train_small(seed=3), train_small(seed=4)
    for key, value in a.model.state_dict().items():
        assert torch.equal(value, b.model.state_dict()[key])
    assert not torch.equal(a.model.head.weight, c.model.head.weight)


def test_early_stopping_and_checkpoints(tmp_path: Path) -> None:
    config = FAST.model_copy(update={"epochs": 50, "learning_rate": 1e-9, "patience": 2, "min_delta": 1.0})
    seed_everything(0)
    result = fit(build("seed002-III", **SMALL), SyntheticTrials(4, 20), SyntheticTrials(2, 20, seed=1), config,
                 architecture="seed002-III", out_dir=tmp_path, quiet=True)
    assert result.card.metrics.epochs_run == 3 and result.card.metrics.stopped_early
    assert set(result.paths) == {"best", "last"}
    best, card = load_controller(result.paths["best"])
    assert card.metrics.best_epoch == 1
    for key, value in result.model.state_dict().items():  # the best weights are the ones returned
        assert torch.equal(value, best.state_dict()[key])


def test_progress_off_a_terminal_is_a_line_per_epoch(capsys: pytest.CaptureFixture[str]) -> None:
    seed_everything(0)
    config = FAST.model_copy(update={"epochs": 2})
    fit(build("seed002-III", **SMALL), SyntheticTrials(4, 20), SyntheticTrials(2, 20, seed=1), config,
        architecture="seed002-III")  # pytest's stderr is no terminal
    lines = capsys.readouterr().err.splitlines()
    assert [line.split(",")[0] for line in lines] == ["seed002-III: 1/2 epochs", "seed002-III: 2/2 epochs"]
    assert ", val " in lines[0] and lines[0].endswith(" s")


def test_feed_forward_nets_train_on_steps_or_on_trials() -> None:
    seed_everything(0)
    config = FAST.model_copy(update={"epochs": 2, "batch_size": 32, "steps_per_epoch": 3})
    on_steps = fit(build("seed001-IV"), SyntheticSteps(4, 20), SyntheticSteps(2, 20, seed=1), config,
                   architecture="seed001-IV", quiet=True)
    assert on_steps.card.metrics.optimiser_steps == 6
    on_trials = fit(build("seed001-I", tactile_fc=(32, 20)), SyntheticTrials(4, 20), None, config,
                    architecture="seed001-I", quiet=True)
    assert on_trials.card.data.n_train_steps == 80 and on_trials.card.metrics.val_loss is not None


def test_parametric_bias_per_trial_learns_apart() -> None:
    config = FAST.model_copy(update={"epochs": 4})
    result = train_small("seed002-IV", config, pb_mode="trial", n_pb=8)
    pb = result.model.pb.detach()
    assert torch.all(pb != 0)  # every trial's PB moved from its initial 0
    assert result.model.task_pb.abs().sum() > 0  # per-task values chosen for control


def test_parametric_bias_per_task_trains_on_many_trials() -> None:
    # pb_mode "task" (the default) keeps two PBs, whatever the number of trials indexed
    result = train_small("seed002-IV", FAST, pb_mode="task")
    twist, push = result.model.pb.detach()
    assert not torch.equal(twist, push)  # each task's PB learned on its own trials


def test_data_that_does_not_fit_is_refused() -> None:
    with pytest.raises(ConfigurationError):
        fit(build("seed002-III", **SMALL), SyntheticSteps(2, 5), None, FAST, architecture="seed002-III", quiet=True)
    with pytest.raises(ConfigurationError):  # per-trial PB table too small for the trials
        fit(build("seed002-IV", pb_mode="trial", n_pb=2, **SMALL), SyntheticTrials(4, 5), None, FAST,
            architecture="seed002-IV", quiet=True)


def test_device_resolution(caplog: pytest.LogCaptureFixture) -> None:
    assert resolve_device("cpu").type == "cpu"
    assert resolve_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    if not torch.cuda.is_available():
        with pytest.raises(ConfigurationError):
            resolve_device("cuda")
    with caplog.at_level(logging.WARNING):
        fit(build("seed001-IV"), [s for s in SyntheticSteps(1, 4)], None,  # type: ignore[arg-type]
            FAST.model_copy(update={"epochs": 1}), architecture="seed001-IV", quiet=True)
    assert "no normalisation" in caplog.text


def test_part_weights_and_residual_joints() -> None:
    config = FAST.model_copy(update={"epochs": 2, "part_weights": {"joints": 10.0}})
    result = train_small(config=config, residual_joints=True)
    assert result.card.kwargs["residual_joints"] is True and result.card.training["part_weights"] == {"joints": 10.0}
    with pytest.raises(ConfigurationError):
        train_small(config=FAST.model_copy(update={"part_weights": {"wrench": 2.0}}), use_wrench=False,
                    output_parts=("joints",))


def test_frozen_layers_keep_their_weights_and_the_rest_learns() -> None:
    seed_everything(0)
    net = build("seed002-III", **SMALL)
    before = {k: v.clone() for k, v in net.state_dict().items()}
    config = FAST.model_copy(update={"frozen": ("encoder.", "lstm.")})
    result = train_small(config=config)
    after = result.model.state_dict()
    for key, value in before.items():
        frozen = key.startswith(("encoder.", "lstm."))
        assert torch.equal(after[key], value) == frozen, key
    assert result.card.training["frozen"] == ["encoder.", "lstm."]
    assert all(p.requires_grad for p in result.model.parameters())  # frozen for that run only


def test_frozen_prefixes_that_name_nothing_or_everything_are_refused() -> None:
    for frozen, message in ((("decoder.",), "name no parameter"), (("",), "freeze every parameter")):
        net = build("seed002-III", **SMALL)
        with pytest.raises(ConfigurationError, match=message):
            fit(net, SyntheticTrials(4, 20), None, FAST.model_copy(update={"frozen": frozen}),
                architecture="seed002-III", quiet=True)
        assert all(p.requires_grad for p in net.parameters())


def test_an_anchor_holds_the_weights_near_their_start_and_still_learns() -> None:
    def distance_moved(anchor: float):  # type: ignore[no-untyped-def]
        seed_everything(0)
        start = {k: v.clone() for k, v in build("seed002-III", **SMALL).state_dict().items()}
        result = train_small(config=FAST.model_copy(update={"anchor": anchor, "learning_rate": 3e-3}))
        moved = sum(float(((result.model.state_dict()[k] - v) ** 2).sum()) for k, v in start.items())
        return moved, result

    free, plain = distance_moved(0.0)
    held, anchored = distance_moved(0.1)
    assert held < 0.1 * free
    assert anchored.card.training["anchor"] == 0.1 and plain.card.training["anchor"] == 0.0
    history = anchored.card.metrics.history
    assert history[-1]["val_loss"] < history[0]["val_loss"]
    same = train_small(config=FAST.model_copy(update={"learning_rate": 3e-3}))
    for key, value in same.model.state_dict().items():  # anchor 0: the run without one
        assert torch.equal(value, plain.model.state_dict()[key]), key


def test_sgd_learns_and_the_card_names_it() -> None:
    result = train_small(config=FAST.model_copy(update={"optimiser": "sgd", "learning_rate": 0.05}))
    history = result.card.metrics.history
    assert history[-1]["val_loss"] < history[0]["val_loss"]
    assert result.card.training["optimiser"] == "sgd" and result.card.training["momentum"] == 0.9
    adam = train_small()
    assert not torch.equal(result.model.head.weight, adam.model.head.weight)
