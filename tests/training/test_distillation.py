"""Rehearsal by distillation: chosen trials learn the initial network's own joint predictions."""

from __future__ import annotations

import pytest
import torch

from handsdk.interfaces.errors import ConfigurationError
from handsdk.models.contract import joint_part
from handsdk.models.registry import build
from handsdk.training.distillation import TeacherJoints
from handsdk.training.synthetic import SyntheticSteps, SyntheticTrials
from handsdk.training.trainer import masked_mse

torch.set_num_threads(1)


def _teacher() -> torch.nn.Module:
    torch.manual_seed(0)
    return build("seed002-III", lstm_size=8, hidden=[8, 8])


def _closed_loop_joints(teacher: torch.nn.Module, item: dict[str, torch.Tensor]) -> torch.Tensor:
    """The teacher's joint predictions stepped one control period at a time, state carried, as
    a controller runs: what the targets must equal."""
    n = int(item["mask"].sum())
    state, out = None, []
    with torch.no_grad():
        for t in range(n):
            step = {k: v[t:t + 1].unsqueeze(0) for k, v in item.items() if k not in ("mask", "trial")}
            prediction, state = teacher(step, state)
            out.append(joint_part(prediction)[0, 0])
    return torch.stack(out)


def test_chosen_trials_take_the_teachers_closed_loop_joints_and_the_others_keep_theirs() -> None:
    trials, teacher = SyntheticTrials(n_trials=5, length=30), _teacher()
    teacher.train()
    distilled = TeacherJoints(trials, teacher, {1, 3}, batch_size=2, quiet=True)
    assert teacher.training  # its mode is restored
    teacher.eval()
    assert len(distilled) == len(trials)
    for i in range(len(trials)):
        item, original = distilled[i], trials[i]
        assert set(item) == set(original)
        for key in original:
            if key != "next_joints" or i not in (1, 3):
                assert torch.equal(item[key], original[key]), (i, key)
        if i in (1, 3):
            n = int(original["mask"].sum())
            torch.testing.assert_close(item["next_joints"][:n], _closed_loop_joints(teacher, original),
                                       atol=1e-5, rtol=1e-4)
            assert not torch.allclose(item["next_joints"][:n], original["next_joints"][:n])
            assert torch.all(item["next_joints"][n:] == 0)  # padding stays empty


def test_the_teacher_scores_zero_joint_loss_on_its_own_targets() -> None:
    trials, teacher = SyntheticTrials(n_trials=4, length=20), _teacher().eval()
    distilled = TeacherJoints(trials, teacher, {0, 1, 2, 3}, quiet=True)
    item = distilled[2]
    with torch.no_grad():
        prediction, _ = teacher({k: v.unsqueeze(0) for k, v in item.items()})
    loss = masked_mse(joint_part(prediction), item["next_joints"].unsqueeze(0), item["mask"].unsqueeze(0))
    assert float(loss) < 1e-10
    labelled = masked_mse(joint_part(prediction), trials[2]["next_joints"].unsqueeze(0), item["mask"].unsqueeze(0))
    assert float(labelled) > 1e-3


def test_single_steps_and_items_without_a_trial_are_refused() -> None:
    with pytest.raises(ConfigurationError, match="single steps"):
        TeacherJoints(SyntheticSteps(n_trials=2, length=5), _teacher(), {0}, quiet=True)

    class NoTrial(torch.utils.data.Dataset[dict[str, torch.Tensor]]):
        def __init__(self) -> None:
            self.inner = SyntheticTrials(n_trials=2, length=5)

        def __len__(self) -> int:
            return 2

        def __getitem__(self, i: int) -> dict[str, torch.Tensor]:
            return {k: v for k, v in self.inner[i].items() if k != "trial"}

    with pytest.raises(ConfigurationError, match="carry 'trial'"):
        TeacherJoints(NoTrial(), _teacher(), {0}, quiet=True)


def test_the_wrapper_shows_the_inner_datasets_attributes() -> None:
    trials = SyntheticTrials(n_trials=2, length=5)
    assert TeacherJoints(trials, _teacher(), set(), quiet=True).normalisation is trials.normalisation
