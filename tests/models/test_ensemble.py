"""An output ensemble: the weighted mean of its members' predictions, each with its own state."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.card import ModelCard, load_controller, save_controller
from handsdk.models.ensemble import Ensemble
from handsdk.models.registry import build

torch.set_num_threads(1)


def members(arch: str, n: int = 2) -> list[torch.nn.Module]:
    nets = []
    for seed in range(n):
        torch.manual_seed(seed)
        nets.append(build(arch).eval())
    return nets


def trial_batch(t: int = 1, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    return {"joints": torch.rand(1, t, 8, generator=g) * 2 - 1, "wrench": torch.rand(1, t, 12, generator=g) * 2 - 1,
            "tactile": torch.rand(1, t, 2, 3, 6, 5, generator=g), "task": torch.ones(1, t, 1)}


def test_each_member_carries_its_own_state_step_by_step() -> None:
    a, b = members("seed002-III")
    ensemble = Ensemble([a, b], [0.25, 0.75]).eval()
    trial = trial_batch(6)
    state_e = state_a = state_b = None
    steps = []
    with torch.no_grad():
        for k in range(6):  # one control period at a time, as the policy runs it
            batch = {key: v[:, k:k + 1] for key, v in trial.items()}
            got, state_e = ensemble(batch, state_e)
            pa, state_a = a(batch, state_a)
            pb, state_b = b(batch, state_b)
            torch.testing.assert_close(got, 0.25 * pa + 0.75 * pb)
            steps.append(got)
        whole, _ = ensemble(trial)  # stepping carries the state as running the trial at once does
    torch.testing.assert_close(torch.cat(steps, dim=1), whole)
    assert ensemble.is_recurrent and state_e is not None and state_e[0].shape[0] == 2  # one layer each


def test_a_feed_forward_ensemble_has_no_state() -> None:
    a, b = members("seed001-IV")
    batch = {"joints": torch.zeros(3, 8), "wrench": torch.ones(3, 12)}
    got, state = Ensemble([a, b], [0.5, 0.5])(batch)
    assert state is None and not Ensemble([a, b], [0.5, 0.5]).is_recurrent
    torch.testing.assert_close(got, (a(batch)[0] + b(batch)[0]) / 2)


@settings(max_examples=20, deadline=None)
@given(st.floats(min_value=0.0, max_value=1.0))
def test_the_prediction_lies_between_the_members(w: float) -> None:
    a, b = members("seed001-IV")
    batch = {"joints": torch.linspace(-1, 1, 8), "wrench": torch.linspace(1, -1, 12)}
    got = Ensemble([a, b], [1 - w, w])(batch)[0]
    pa, pb = a(batch)[0], b(batch)[0]
    assert torch.all(got >= torch.minimum(pa, pb) - 1e-5) and torch.all(got <= torch.maximum(pa, pb) + 1e-5)


def test_ensembles_that_cannot_be_built_are_refused() -> None:
    a, b = members("seed001-IV")
    with pytest.raises(ConfigurationError, match="at least two"):
        Ensemble([a], [1.0])
    with pytest.raises(ConfigurationError, match="one architecture"):
        Ensemble([a, build("seed001-I")], [0.5, 0.5])
    with pytest.raises(ConfigurationError, match="one architecture"):
        Ensemble([a, build("seed001-IV", hidden=(10, 10))], [0.5, 0.5])
    for bad in ([1.0], [0.7, 0.7], [-0.5, 1.5], [float("nan"), 1.0]):
        with pytest.raises(ConfigurationError, match="weight"):
            Ensemble([a, b], bad)


def test_a_saved_ensemble_loads_as_one_from_its_card(tmp_path: Path) -> None:
    a, b = members("seed002-III")
    card = ModelCard.for_model("seed002-III", a).model_copy(update={"ensemble": [0.5, 0.5]})
    save_controller(tmp_path / "e", Ensemble([a, b], [0.5, 0.5]), card)
    loaded, loaded_card = load_controller(tmp_path / "e")
    assert isinstance(loaded, Ensemble) and loaded_card.ensemble == [0.5, 0.5]
    batch = trial_batch(4)
    with torch.no_grad():
        torch.testing.assert_close(loaded(batch)[0], (a(batch)[0] + b(batch)[0]) / 2)
    broken = card.model_copy(update={"ensemble": [1.0]})  # a card naming one member is refused
    save_controller(tmp_path / "one", Ensemble([a, b], [0.5, 0.5]), broken)
    with pytest.raises(ConfigurationError, match="at least two"):
        load_controller(tmp_path / "one")


def test_a_mix_that_follows_the_task_serves_each_task_its_own_mix() -> None:
    a, b = members("seed002-III")
    ensemble = Ensemble([a, b], [0.0, 1.0], push_weights=[0.5, 0.5]).eval()
    trial = trial_batch(5)
    with torch.no_grad():
        predictions = {}
        for task in (-1.0, 0.0, 1.0, 3.0):
            batch = {**trial, "task": torch.full((1, 5, 1), task)}
            predictions[task] = (ensemble(batch)[0], a(batch)[0], b(batch)[0])
    got, pa, pb = predictions[-1.0]
    assert torch.equal(got, pb)  # bit for bit: a member weighted 1 at twist predicts as it does alone
    got, pa, pb = predictions[1.0]
    torch.testing.assert_close(got, 0.5 * pa + 0.5 * pb)
    got, pa, pb = predictions[0.0]  # half way between the two mixes: 0.25, 0.75
    torch.testing.assert_close(got, 0.25 * pa + 0.75 * pb)
    got, pa, pb = predictions[3.0]  # outside [-1, 1] the push mix holds
    torch.testing.assert_close(got, 0.5 * pa + 0.5 * pb)


def test_a_batch_of_tasks_mixes_each_sample_by_its_own_task() -> None:
    a, b = members("seed002-III")
    ensemble = Ensemble([a, b], [1.0, 0.0], push_weights=[0.0, 1.0]).eval()
    batch = {key: v.expand(2, *v.shape[1:]).clone() for key, v in trial_batch(3).items()}
    batch["task"] = torch.tensor([-1.0, 1.0]).view(2, 1, 1).expand(2, 3, 1)
    with torch.no_grad():
        got, pa, pb = ensemble(batch)[0], a(batch)[0], b(batch)[0]
    assert torch.equal(got[0], pa[0]) and torch.equal(got[1], pb[1])


def test_a_task_mix_is_refused_where_it_cannot_apply() -> None:
    a, b = members("seed001-IV")  # reads no task parameter
    with pytest.raises(ConfigurationError, match="read the task parameter"):
        Ensemble([a, b], [0.5, 0.5], push_weights=[0.0, 1.0])
    c, d = members("seed002-III")
    for bad in ([1.0], [0.7, 0.7], [-0.5, 1.5]):
        with pytest.raises(ConfigurationError, match="weight"):
            Ensemble([c, d], [0.5, 0.5], push_weights=bad)


def test_a_saved_task_mix_loads_with_its_card(tmp_path: Path) -> None:
    a, b = members("seed002-III")
    card = ModelCard.for_model("seed002-III", a).model_copy(update={"ensemble": [0.0, 1.0], "ensemble_push": [0.5, 0.5]})
    save_controller(tmp_path / "e", Ensemble([a, b], [0.0, 1.0], [0.5, 0.5]), card)
    loaded, loaded_card = load_controller(tmp_path / "e")
    assert isinstance(loaded, Ensemble) and loaded.push_mix == [0.5, 0.5] and loaded_card.ensemble_push == [0.5, 0.5]
    push = trial_batch(4)  # task +1
    with torch.no_grad():
        torch.testing.assert_close(loaded(push)[0], (a(push)[0] + b(push)[0]) / 2)
