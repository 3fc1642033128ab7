"""The policy wrapper: physical units in, joint targets out, state between calls."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.card import ModelCard, save_controller
from handsdk.models.policy import ControllerPolicy
from handsdk.models.registry import build

sys.path.insert(0, str(Path(__file__).parents[1] / "data"))  # the data tests' fake recorded rig
from data_rigs import record_fake_episodes

torch.set_num_threads(1)


def obs(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(0, 1, 8), rng.normal(0, 1, 12), rng.uniform(0, 2, (2, 24, 3))


def policy(name: str = "seed002-III") -> ControllerPolicy:
    torch.manual_seed(0)
    net = build(name)
    return ControllerPolicy(net, ModelCard.for_model(name, net))


def test_recurrent_state_is_kept_and_reset() -> None:
    p = policy()
    first = [p(*obs(i), task=-1.0) for i in range(3)]
    p.reset()
    again = [p(*obs(i), task=-1.0) for i in range(3)]
    np.testing.assert_allclose(first, again)
    fresh = policy()(*obs(2), task=-1.0)
    assert not np.allclose(fresh, first[2])  # the third step depended on the first two
    assert first[0].shape == (8,) and first[0].dtype == np.float64


def test_feed_forward_policy_has_no_memory() -> None:
    p = policy("seed001-IV")
    a = p(*obs(0))
    p(*obs(1))
    np.testing.assert_allclose(p(*obs(0)), a)


@pytest.mark.parametrize("bad", [
    (np.zeros(7), np.zeros(12), np.zeros((2, 24, 3))),
    (np.zeros(8), np.zeros(12), np.zeros((2, 3, 6, 5))),
    (np.full(8, np.nan), np.zeros(12), np.zeros((2, 24, 3))),
])
def test_bad_observations_are_refused(bad: tuple[np.ndarray, ...]) -> None:
    with pytest.raises(ConfigurationError):
        policy()(*bad)


def test_policy_normalises_like_the_training_dataset(tmp_path: Path) -> None:
    """A raw recorded step through the policy = the dataset's normalised sample through the net."""
    from handsdk.data.datasets import SequenceDataset
    from handsdk.data.episode import Episode, episode_paths
    from handsdk.data.features import step_arrays
    from handsdk.training.trainer import _normalisation

    record_fake_episodes(tmp_path / "runs", n_episodes=2, n_steps=12)
    paths = episode_paths(tmp_path / "runs")
    ds = SequenceDataset(paths)
    torch.manual_seed(0)
    net = build("seed002-III").eval()
    card = ModelCard.for_model("seed002-III", net, normalisation=_normalisation(None, ds))
    save_controller(tmp_path / "ctl", net, card)
    p = ControllerPolicy.from_file(tmp_path / "ctl")

    raw = step_arrays(Episode.open(paths[1]), 1)
    item = ds[1]
    with torch.no_grad():
        expect, _ = net({k: v[None, :5] for k, v in item.items() if k in net.input_keys})
    got = [p(raw.joints[t], raw.wrench[t], raw.tactile[t], task=float(raw.task[t, 0])) for t in range(5)]
    want = card.normalisation.denormalise("joints", expect[0, :, :8].numpy())
    np.testing.assert_allclose(np.array(got), want, rtol=1e-4, atol=1e-5)


def test_pretrained_lists_what_ships(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from handsdk.models import card as card_module

    monkeypatch.setattr(card_module, "_weights_folder", lambda: tmp_path)
    with pytest.raises(ConfigurationError, match="no shipped controller 'twist_push'"):
        ControllerPolicy.pretrained("twist_push")
    torch.manual_seed(0)
    net = build("seed002-III")
    save_controller(tmp_path / "twist_push", net, ModelCard.for_model("seed002-III", net), dtype="float16")
    assert card_module.shipped_controllers() == ["twist_push"]
    assert ControllerPolicy.pretrained("twist_push").card.architecture == "seed002-III"
