"""The controller shipped in the package: loads without code, is small, and works closed loop."""

from __future__ import annotations

import pytest
import torch

from handsdk.config import seed_rig_config
from handsdk.models.card import read_card, shipped_controllers, shipped_path
from handsdk.rig import Rig
from handsdk.sim.tasks import run_episode
from handsdk.skills.learned import Push, Twist
from handsdk.skills.postures import load_postures

torch.set_num_threads(1)


def test_twist_push_ships_as_safetensors_and_a_card() -> None:
    assert "twist_push" in shipped_controllers()
    stem = shipped_path("twist_push")
    weights = stem.with_suffix(".safetensors")
    assert weights.stat().st_size < 2_000_000  # small enough to live in the package
    card = read_card(stem)
    assert card.architecture == "seed002-III" and "task" in card.inputs.keys
    assert sorted(t.split()[0] for t in card.data.tasks) == ["push", "twist"]  # "push x682"
    assert card.weights_dtype == "float16"


@pytest.mark.parametrize("skill_class", [Twist, Push])
def test_the_shipped_skill_succeeds_from_a_centred_grasp(skill_class: type[Twist]) -> None:
    postures = load_postures("sphere_40")
    skill = skill_class.pretrained(postures)
    with Rig.from_config(seed_rig_config(seed=0)) as rig:
        outcome = run_episode(rig, skill, postures, skill.task)
    assert outcome.success, outcome.reason
