"""Saving and loading controllers: safetensors + JSON card, never unpickling."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.card import ModelCard, load_controller, read_card, save_controller
from handsdk.models.contract import INPUT_SHAPES
from handsdk.models.normalisation import Normalisation
from handsdk.models.registry import build

torch.set_num_threads(1)


def seq() -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(1)
    return {k: torch.rand(1, 4, *s, generator=g) for k, s in INPUT_SHAPES.items()}


def saved(tmp_path: Path, name: str = "seed002-IV", dtype: str = "float32", **kw: object) -> tuple[torch.nn.Module, Path]:
    torch.manual_seed(0)
    net = build(name, **kw).eval()
    norm = Normalisation.from_arrays(joints=(np.zeros(8), np.ones(8)))
    card = ModelCard.for_model(name, net, normalisation=norm)
    save_controller(tmp_path / "ctl", net, card, dtype=dtype)  # type: ignore[arg-type]
    return net, tmp_path / "ctl"


def test_round_trip_gives_the_same_network(tmp_path: Path) -> None:
    net, stem = saved(tmp_path, pb_mode="trial", n_pb=4)
    loaded, card = load_controller(stem)
    assert card.architecture == "seed002-IV" and card.kwargs["n_pb"] == 4
    assert card.inputs.keys == ["joints", "tactile", "task"] and card.inputs.recurrent
    assert card.inputs.output_slices == {"joints": [0, 8]}
    assert card.normalisation.bounds("joints") is not None
    with torch.no_grad():
        torch.testing.assert_close(loaded(seq())[0], net(seq())[0])
    assert not loaded.training


def test_a_stem_with_a_dot_keeps_it(tmp_path: Path) -> None:
    # "soup_0.5" is a stem, not "soup_0" with a suffix: two averages must not overwrite each other
    torch.manual_seed(0)
    nets = {w: build("seed001-IV").eval() for w in ("0.5", "0.3")}
    for w, net in nets.items():
        weights, card = save_controller(tmp_path / f"soup_{w}", net, ModelCard.for_model("seed001-IV", net))
        assert (weights.name, card.name) == (f"soup_{w}.safetensors", f"soup_{w}.json")
    batch = {"joints": torch.zeros(1, 8), "wrench": torch.ones(1, 12)}
    for w, net in nets.items():
        for name in (f"soup_{w}", f"soup_{w}.json", f"soup_{w}.safetensors"):
            loaded, _ = load_controller(tmp_path / name)
            with torch.no_grad():
                torch.testing.assert_close(loaded(batch)[0], net(batch)[0])


def test_float16_weights_are_half_the_size_and_close(tmp_path: Path) -> None:
    net, stem32 = saved(tmp_path / "a")
    _, stem16 = saved(tmp_path / "b", dtype="float16")
    size = lambda s: s.with_suffix(".safetensors").stat().st_size  # noqa: E731
    assert size(stem16) < 0.55 * size(stem32)
    loaded, card = load_controller(stem16)
    assert card.weights_dtype == "float16"
    with torch.no_grad():
        torch.testing.assert_close(loaded(seq())[0], net(seq())[0], rtol=0.02, atol=0.02)


def test_weights_alone_suffice(tmp_path: Path) -> None:
    _, stem = saved(tmp_path)
    stem.with_suffix(".json").unlink()
    assert read_card(stem.with_suffix(".safetensors")).architecture == "seed002-IV"
    load_controller(stem.with_suffix(".safetensors"))


def test_loading_never_unpickles(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _, stem = saved(tmp_path)

    def refuse(*_: object, **__: object) -> None:
        raise AssertionError("unpickling attempted")

    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(torch, "load", refuse)
    load_controller(stem)


@pytest.mark.parametrize("edit", [
    {"architecture": "seed009-I"},
    {"class_name": "Seed001Net"},
    {"kwargs": {"lstm_size": 100}},
    {"kwargs": {"no_such_argument": 1}},
    {"format": "something-else/2"},
    {"unexpected": 1},
])
def test_bad_cards_are_refused(tmp_path: Path, edit: dict[str, object]) -> None:
    _, stem = saved(tmp_path)
    card_path = stem.with_suffix(".json")
    data = json.loads(card_path.read_text())
    if "kwargs" in edit:
        data["kwargs"].update(edit["kwargs"])  # type: ignore[arg-type]
    else:
        data.update(edit)
    card_path.write_text(json.dumps(data))
    with pytest.raises(ConfigurationError):
        load_controller(stem)


def test_missing_and_corrupt_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigurationError):
        load_controller(tmp_path / "nothing")
    _, stem = saved(tmp_path)
    stem.with_suffix(".safetensors").write_bytes(b"\x08\x00\x00\x00\x00\x00\x00\x00garbage!")
    with pytest.raises(ConfigurationError):
        load_controller(stem)
