"""The dynamics ensemble: independent members, the seed's masked NLL, the mixture's moments,
training that learns a known dynamics, and safetensors + card round trips."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.roll_stick.data import Transitions
from handsdk.roll_stick.model import (
    DynamicsEnsemble,
    _nll,
    angle_error,
    features,
    table1_errors,
    tactile_features,
)
from handsdk.roll_stick.weights import DynamicsCard, input_names, load_dynamics, save_dynamics

torch.set_num_threads(1)


def test_angles_enter_as_the_double_angle_pair() -> None:
    f = tactile_features(np.array([[1.0, 2.0, 3.0, np.pi / 2], [1.0, 2.0, 3.0, -np.pi / 2]]))
    assert np.allclose(f[0], f[1])  # the axis has no sign: +-pi/2 is one angle
    assert angle_error(np.pi / 2 - 0.01, -np.pi / 2 + 0.01) == pytest.approx(0.02)


def test_members_are_initialised_independently() -> None:
    model = DynamicsEnsemble(20, torques=False)
    first = model.mlp.net[0].weight  # type: ignore[union-attr]
    assert first.shape[0] == 16
    assert not torch.allclose(first[0], first[1])


def test_a_failed_next_grasp_trains_only_the_strength() -> None:
    mean = torch.zeros(1, 2, 5, requires_grad=True)
    log_var = torch.zeros(1, 2, 5)
    target = torch.ones(1, 2, 5)
    _nll(mean, log_var, target, torch.tensor([[1.0, 0.0]])).backward()  # type: ignore[no-untyped-call]
    grad = mean.grad
    assert grad is not None
    assert torch.all(grad[0, 1, 1:] == 0) and grad[0, 1, 0] != 0  # failed row: s only
    assert torch.all(grad[0, 0] != 0)


def test_the_ensemble_reports_the_mixture_mean_and_covariance(trained: tuple[DynamicsEnsemble, Transitions]) -> None:
    model, data = trained
    x = torch.as_tensor(features(data, False)[:5], dtype=torch.float32)
    with torch.no_grad():
        mu, var = model.members_output(x)
        pred = model.predict(x)
    assert torch.allclose(pred.mean, mu.mean(0), atol=1e-5)
    centred = mu - mu.mean(0)
    expected = torch.diag_embed(var).mean(0) + torch.einsum("mbi,mbj->bij", centred, centred) / mu.shape[0]
    assert torch.allclose(pred.cov, expected, atol=1e-4)
    assert torch.all(torch.linalg.eigvalsh(pred.cov.double()) > -1e-6)


def test_training_learns_the_rolling_and_the_falls(trained: tuple[DynamicsEnsemble, Transitions]) -> None:
    model, data = trained
    errors = table1_errors(model, data, threshold=1.0)
    spread = np.abs(data.next_tactile[data.success, 2] - data.next_tactile[data.success, 2].mean()).mean()
    assert errors["y_mm"][0] < 0.4 * spread  # a constant prediction: 1.0 * spread
    x = torch.as_tensor(features(data, False), dtype=torch.float32)
    with torch.no_grad():
        weak = model.predict(x).weak_probability(1.0).numpy()
    assert weak[~data.success].mean() > 3 * weak[data.success].mean()


def test_weights_and_card_round_trip(tmp_path: Path, trained: tuple[DynamicsEnsemble, Transitions]) -> None:
    model, data = trained
    card = DynamicsCard(members=4, n_in=model.n_in, torques=False, inputs=input_names(False), grasp_strength=1.0,
                        actions=[[0.0] * 7])
    weights, card_path = save_dynamics(tmp_path / "dyn", model, card)
    loaded, loaded_card = load_dynamics(tmp_path / "dyn")
    x = torch.as_tensor(features(data, False)[:3], dtype=torch.float32)
    with torch.no_grad():
        assert torch.allclose(loaded.predict(x).mean, model.predict(x).mean, atol=1e-5)
    assert loaded_card.actions == [[0.0] * 7] and len(loaded_card.inputs) == model.n_in
    card_path.unlink()  # the header alone carries the card
    assert load_dynamics(weights)[1].n_in == model.n_in
    with pytest.raises(ConfigurationError, match="takes 20 inputs"):
        loaded.predict(torch.zeros(1, 3))


def test_a_damaged_card_is_a_configuration_error(tmp_path: Path) -> None:
    (tmp_path / "bad.json").write_text(json.dumps({"format": "handsdk-roll-stick/1"}))
    with pytest.raises(ConfigurationError, match="roll-stick card"):
        load_dynamics(tmp_path / "bad")
    with pytest.raises(ConfigurationError, match="not a roll-stick transitions file"):
        Transitions.load(tmp_path / "bad.json")
