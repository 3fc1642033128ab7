"""Averaging fine-tunes: their weights (the arithmetic, what must match, the card, the command) and their outputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

from handsdk.cli import main
from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.averaging import average_controllers, ensemble_controllers, mixing_weights
from handsdk.models.card import ModelCard, load_controller, read_card, save_controller
from handsdk.models.ensemble import Ensemble
from handsdk.models.normalisation import Normalisation
from handsdk.models.registry import build

torch.set_num_threads(1)
NORM = Normalisation.from_arrays(joints=(np.zeros(8), np.ones(8)))


def saved(tmp_path: Path, name: str, seed: int, arch: str = "seed002-III", norm: Normalisation = NORM,
          **kw: object) -> Path:
    torch.manual_seed(seed)
    net = build(arch, **kw)
    card = ModelCard.for_model(arch, net, normalisation=norm)
    card.data.source, card.data.tasks = f"source of {name}", [f"twist x{seed + 1}", "push x5"]
    card.data.objects = [f"sphere 40 mm x{seed + 3}", f"egg {40 + seed} mm x2"]
    save_controller(tmp_path / name, net, card)
    return tmp_path / name


def test_the_average_is_the_weighted_mean_of_every_tensor(tmp_path: Path) -> None:
    a, b = saved(tmp_path, "a", 0), saved(tmp_path, "b", 1)
    model, card = average_controllers([a, b], [3, 1])  # scaled to 0.75, 0.25
    sa, sb = load_controller(a)[0].state_dict(), load_controller(b)[0].state_dict()
    for key, value in model.state_dict().items():
        torch.testing.assert_close(value, 0.75 * sa[key] + 0.25 * sb[key])
    assert [x["weight"] for x in card.training["average"]] == [0.75, 0.25]
    assert card.normalisation == NORM and card.metrics.epochs_run == 0
    assert card.data.tasks == ["push", "twist"]  # names: the sources' episode counts do not add up
    assert card.data.objects == ["egg 40 mm", "egg 41 mm", "sphere 40 mm"]
    assert all(text in card.data.source for text in ("0.75 x", "source of a", "source of b"))


def test_equal_weights_by_default_and_the_average_of_one_network_is_itself(tmp_path: Path) -> None:
    a = saved(tmp_path, "a", 0)
    model, card = average_controllers([a, a, a])
    for key, value in model.state_dict().items():
        torch.testing.assert_close(value, load_controller(a)[0].state_dict()[key])
    assert [x["weight"] for x in card.training["average"]] == pytest.approx([1 / 3] * 3)


@pytest.mark.parametrize("other", [
    {"arch": "seed002-II"},                                               # another architecture
    {"hidden": (50, 100)},                                                # other constructor arguments
    {"norm": Normalisation.from_arrays(joints=(np.ones(8), np.ones(8)))},  # other statistics
])
def test_networks_that_do_not_read_alike_are_refused(tmp_path: Path, other: dict[str, object]) -> None:
    a = saved(tmp_path, "a", 0)
    b = saved(tmp_path, "b", 1, **other)  # type: ignore[arg-type]
    with pytest.raises(ConfigurationError, match="differ"):
        average_controllers([a, b])


def test_bad_sources_and_weights_are_refused(tmp_path: Path) -> None:
    a = saved(tmp_path, "a", 0)
    with pytest.raises(ConfigurationError, match="at least two"):
        average_controllers([a])
    with pytest.raises(ConfigurationError, match="no controller"):
        average_controllers([a, tmp_path / "missing"])
    for bad in ([1.0], [-1.0, 2.0], [math.nan, 1.0], [math.inf, 1.0], [0.0, 0.0]):
        with pytest.raises(ConfigurationError):
            average_controllers([a, a], bad)


@given(st.lists(st.floats(min_value=0, max_value=1e6, allow_nan=False), min_size=1, max_size=6))
def test_mixing_weights_are_a_convex_combination_or_an_error(weights: list[float]) -> None:
    if sum(weights) <= 0:
        with pytest.raises(ConfigurationError):
            mixing_weights(weights, len(weights))
        return
    mix = mixing_weights(weights, len(weights))
    assert sum(mix) == pytest.approx(1.0) and all(m >= 0 for m in mix)
    assert all(m == pytest.approx(w / sum(weights)) for m, w in zip(mix, weights))


def test_the_command_writes_a_loadable_controller(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a, b = saved(tmp_path, "a", 0), saved(tmp_path, "b", 1)
    assert main(["average", str(a), str(b), "--weights", "1", "1", "--out", str(tmp_path / "soup")]) == 0
    assert "0.5 x" in capsys.readouterr().out
    _model, card = load_controller(tmp_path / "soup")
    assert card.weights_dtype == "float16" and read_card(tmp_path / "soup").training == card.training
    assert main(["average", str(a), "--out", str(tmp_path / "x")]) == 2
    assert "at least two" in capsys.readouterr().err
    assert not (tmp_path / "x.safetensors").exists()


def test_shipped_weights_are_named_as_on_the_command_line(tmp_path: Path) -> None:
    model, card = average_controllers(["pretrained:twist_push", "pretrained:twist_push"])
    shipped = load_controller(Path(__file__).parents[2] / "handsdk/models/weights/twist_push")[0].state_dict()
    for key, value in model.state_dict().items():
        torch.testing.assert_close(value, shipped[key])
    assert card.training["average"][0]["controller"] == "pretrained:twist_push"


def test_kept_layers_come_from_the_first_controller_unchanged(tmp_path: Path) -> None:
    a, b = saved(tmp_path, "a", 0), saved(tmp_path, "b", 1)
    model, card = average_controllers([a, b], keep=["encoder."])
    sa, sb = load_controller(a)[0].state_dict(), load_controller(b)[0].state_dict()
    for key, value in model.state_dict().items():
        expected = sa[key] if key.startswith("encoder.") else 0.5 * sa[key] + 0.5 * sb[key]
        torch.testing.assert_close(value, expected)
    assert card.training["kept_from_first"] == ["encoder."] and "encoder. kept from" in card.data.source
    with pytest.raises(ConfigurationError, match="name no tensor"):
        average_controllers([a, b], keep=["decoder."])
    assert main(["average", str(a), str(b), "--keep", "encoder.", "--out", str(tmp_path / "k")]) == 0
    assert load_controller(tmp_path / "k")[1].training["kept_from_first"] == ["encoder."]


def test_an_ensemble_keeps_each_network_and_averages_their_predictions(tmp_path: Path) -> None:
    a, b = saved(tmp_path, "a", 0), saved(tmp_path, "b", 1)
    model, card = ensemble_controllers([a, b], [1, 3])
    assert isinstance(model, Ensemble) and card.ensemble == [0.25, 0.75]
    for i, source in enumerate((a, b)):  # the members' weights are the sources', unblended
        for key, value in load_controller(source)[0].state_dict().items():
            torch.testing.assert_close(model.state_dict()[f"members.{i}.{key}"], value)
    assert [x["weight"] for x in card.training["ensemble"]] == [0.25, 0.75]
    assert card.normalisation == NORM and card.metrics.epochs_run == 0
    assert all(text in card.data.source for text in ("output ensemble of 0.25 x", "source of a", "source of b"))
    with pytest.raises(ConfigurationError, match="differ"):
        ensemble_controllers([a, saved(tmp_path, "c", 2, hidden=(50, 100))])
    save_controller(tmp_path / "e", model, card)
    with pytest.raises(ConfigurationError, match="ensembles already"):
        ensemble_controllers([tmp_path / "e", tmp_path / "e"])


def test_the_command_writes_an_ensemble_with_outputs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a, b = saved(tmp_path, "a", 0), saved(tmp_path, "b", 1)
    assert main(["average", str(a), str(b), "--outputs", "--out", str(tmp_path / "e")]) == 0
    assert "ensemble): 0.5 x" in capsys.readouterr().out
    model, card = load_controller(tmp_path / "e")
    assert isinstance(model, Ensemble) and card.ensemble == [0.5, 0.5]
    # fine-tune its networks instead
    assert main(["train", "--synthetic", "--init", str(tmp_path / "e"), "--out", str(tmp_path / "t")]) == 2
    assert "is an ensemble of 2 networks" in capsys.readouterr().err
    assert main(["average", str(a), str(b), "--outputs", "--keep", "encoder.", "--out", str(tmp_path / "x")]) == 2
    assert "--keep applies to a weight average" in capsys.readouterr().err
    assert not (tmp_path / "x.safetensors").exists()


def test_an_ensemble_whose_mix_follows_the_task(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a, b = saved(tmp_path, "a", 0), saved(tmp_path, "b", 1)
    model, card = ensemble_controllers([a, b], [0, 1], push_weights=[1, 1])  # scaled to 0.5, 0.5
    assert isinstance(model, Ensemble) and model.push_mix == [0.5, 0.5]
    assert card.ensemble == [0.0, 1.0] and card.ensemble_push == [0.5, 0.5]
    assert [x["weight"] for x in card.training["ensemble_push"]] == [0.5, 0.5]
    assert "at push 0.5 x" in card.data.source and ", at twist 0 x" in card.data.source
    with pytest.raises(ConfigurationError, match="one each"):
        ensemble_controllers([a, b], push_weights=[1.0])
    out = tmp_path / "g"
    assert main(["average", str(a), str(b), "--outputs", "--weights", "0", "1", "--push-weights", "0.5", "0.5",
                 "--out", str(out)]) == 0
    assert "at twist 0 x" in capsys.readouterr().out and load_controller(out)[1].ensemble_push == [0.5, 0.5]
    assert main(["average", str(a), str(b), "--push-weights", "0.5", "0.5", "--out", str(tmp_path / "x")]) == 2
    assert "add --outputs" in capsys.readouterr().err and not (tmp_path / "x.safetensors").exists()
